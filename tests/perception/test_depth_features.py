"""Eq. (1) depth comparison features: background constant, depth invariance."""

import numpy as np

from dressbot.perception.depth_features import BACKGROUND_DEPTH_M, DepthStack, depth_features, sample_offsets
from dressbot.tasks.jacket.motions import motion_poses
from dressbot.tasks.jacket.topview import (
    TopViewCameraConfig,
    TopViewRenderer,
    UserPlacement,
    body_geometry,
    topview_user,
)


def test_probes_outside_image_or_on_background_read_the_constant():
    D = np.zeros((40, 50), np.float32)
    D[10:20, 10:30] = 1.0
    D[15, 15] = 2.0
    st = DepthStack([D])
    z = np.zeros(4, np.int64)
    vals = st.read(z, np.array([15, 0, -5, 15]), np.array([15, 0, 10, 100]))
    np.testing.assert_array_equal(vals, [2.0, BACKGROUND_DEPTH_M, BACKGROUND_DEPTH_M, BACKGROUND_DEPTH_M])
    # feature of a pixel with itself is 0; a probe far away reads background: f = BG - d
    theta = np.array([[0, 0, 0, 0], [0, 0, 0, 500.0]], np.float32)
    f = depth_features(st, np.zeros(1, np.int64), np.array([12]), np.array([12]), np.array([1.0], np.float32), theta)
    np.testing.assert_allclose(f, [[0.0, 1.0 - BACKGROUND_DEPTH_M]])


def test_several_images_do_not_leak_into_each_other():
    A = np.zeros((30, 30), np.float32)
    A[5:10, 5:10] = 1.0
    B = np.zeros((30, 30), np.float32)
    B[20:25, 20:25] = 3.0
    st = DepthStack([A, B])
    idx = np.array([7, 22, 7, 22])
    np.testing.assert_array_equal(st.read(np.array([0, 0, 1, 1]), idx, idx),
                                  [1.0, BACKGROUND_DEPTH_M, BACKGROUND_DEPTH_M, 3.0])


def _frame_shifted(shift_m: float):
    cam = TopViewCameraConfig(depth_noise_coeff_per_m=0.0)
    T = cam.T_robot_camera()
    axis = T[:3, 2]
    # move the person along the optical axis (x and z of the robot frame), floor far away
    body = topview_user(placement=UserPlacement(base_xy_m=(0.55 + shift_m * axis[0], 0.0)))
    q = motion_poses("A", 1, body, np.random.default_rng(0))
    geometry = body_geometry(body, q).shifted([0.0, 0.0, shift_m * axis[2]])
    f = TopViewRenderer(cam, floor_z_m=-50.0).render(geometry, noise=False)
    return np.where(f.label >= 0, f.depth_m, 0.0), f


def _same(f0, f1):
    """Equal up to 3 cm, or both a body-minus-background difference of the same sign.

    A probe on the background reads the constant, so body/background features shift with the body's
    depth; they still split the same way under any threshold between the two modes.
    """
    bg = (np.abs(f0) > 5) & (np.abs(f1) > 5) & (np.sign(f0) == np.sign(f1))
    return (np.abs(f0 - f1) < 0.03) | bg


def test_features_are_depth_invariant_up_to_sampling():
    cam = TopViewCameraConfig()
    K = cam.K()
    rng = np.random.default_rng(1)
    theta = sample_offsets(300, 130.0, rng)
    D0, _ = _frame_shifted(0.0)
    D1, _ = _frame_shifted(0.25)
    rows, cols = np.nonzero(D0 > 0)
    pick = rng.choice(rows.size, 400, replace=False)
    r0, c0 = rows[pick], cols[pick]
    z0 = D0[r0, c0]
    # camera-frame point of each pixel, moved 0.25 m along the optical axis, re-projected
    x = (c0 - K[0, 2]) / K[0, 0] * z0
    y = (r0 - K[1, 2]) / K[1, 1] * z0
    z1 = z0 + 0.25
    c1 = np.rint(K[0, 0] * x / z1 + K[0, 2]).astype(int)
    r1 = np.rint(K[1, 1] * y / z1 + K[1, 2]).astype(int)
    ok = D1[r1, c1] > 0
    st = DepthStack([D0, D1])
    f0 = depth_features(st, np.zeros(ok.sum(), np.int64), r0[ok], c0[ok], D0[r0, c0][ok].astype(np.float32), theta)
    f1 = depth_features(st, np.ones(ok.sum(), np.int64), r1[ok], c1[ok], D1[r1, c1][ok].astype(np.float32), theta)
    same = _same(f0, f1)
    # without the 1/d normalisation the probes land on different body points
    g0 = depth_features(st, np.zeros(ok.sum(), np.int64), r0[ok], c0[ok], np.ones(ok.sum(), np.float32), theta)
    g1 = depth_features(st, np.ones(ok.sum(), np.int64), r1[ok], c1[ok], np.ones(ok.sum(), np.float32), theta)
    same_raw = _same(g0, g1)
    assert ok.mean() > 0.9
    assert same.mean() > 0.78  # 0.84 measured (0.25 m farther; silhouettes and rounding differ)
    assert same.mean() > same_raw.mean() + 0.15  # un-normalised offsets: 0.59

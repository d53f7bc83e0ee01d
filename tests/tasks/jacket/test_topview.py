"""Top-view renderer of the jacket's user: closed-form depths, fast/reference paths, the shared body."""

import math

import numpy as np
import pytest

from dressbot.humans import BODY_SIZES, UpperBody, right_arm_limitation
from dressbot.perception.part_labels import HEAD_LABEL, PARTS
from dressbot.tasks.jacket.dataset import DatasetConfig, generate_frames
from dressbot.tasks.jacket.motions import motion_poses
from dressbot.tasks.jacket.topview import (
    BodyGeometry,
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    topview_user,
)


def test_sphere_depth_matches_closed_form():
    cam = TopViewCameraConfig()
    r = TopViewRenderer(cam)
    T = cam.T_robot_camera()
    centre = T[:3, 3] + 0.9 * T[:3, 2]  # 0.9 m along the optical axis
    caps = BodyGeometry.from_capsules(centre[None, None], centre[None, None], np.array([0.1]), np.array([0]))
    f = r.render(caps, noise=False)
    H, W = cam.height, cam.width
    # the principal point is between pixels; the four centre pixels see the sphere at ~0.8 m
    z = f.depth_m[H // 2 - 1 : H // 2 + 1, W // 2 - 1 : W // 2 + 1]
    assert np.allclose(z, 0.8, atol=2e-4)
    # apparent radius: pixels hit ~ pi (f r / sqrt(d^2 - r^2))^2
    fpx = cam.K()[0, 0]
    expect = math.pi * (fpx * 0.1 / math.sqrt(0.9**2 - 0.1**2)) ** 2
    assert (f.label == 0).sum() == pytest.approx(expect, rel=0.02)


def test_box_depth_and_area_match_closed_form():
    cam = TopViewCameraConfig()
    T = cam.T_robot_camera()
    R_cam = T[:3, :3]  # a box with axes along the optical frame, its front face 0.8 m from the camera
    centre = T[:3, 3] + 0.85 * R_cam[:, 2]
    half = np.array([0.10, 0.06, 0.05])
    g = BodyGeometry(np.zeros((1, 0, 3)), np.zeros((1, 0, 3)), np.zeros(0), np.zeros(0, np.int64),
                     centre[None, None], R_cam[None, None], half[None], np.array([3]))
    for fast in (True, False):
        f = TopViewRenderer(cam, fast=fast).render(g, noise=False)
        hit = f.label == 3
        np.testing.assert_allclose(f.depth_m[hit], 0.8, atol=1e-5)
        fpx = cam.K()[0, 0]
        assert hit.sum() == pytest.approx((2 * 0.10 * fpx / 0.8) * (2 * 0.06 * fpx / 0.8), rel=0.02)


def test_numba_and_numpy_renderers_agree(camera):
    body = topview_user()
    q = motion_poses("D", 3, body, np.random.default_rng(0))
    geometry = body_geometry(body, q)
    assert geometry.box_half_m.shape[0] == 6  # torso and pelvis halves, two hands
    fast, slow = TopViewRenderer(camera, fast=True), TopViewRenderer(camera, fast=False)
    for i in range(3):
        a, b = fast.render(geometry, i, noise=False), slow.render(geometry, i, noise=False)
        same = a.label == b.label
        assert same.mean() > 0.9999
        both = same & (a.label >= 0)
        np.testing.assert_allclose(a.depth_m[both], b.depth_m[both], atol=1e-5)
        assert set(np.unique(a.label)) >= {0, 1, HEAD_LABEL}


def test_user_is_the_shared_upper_body():
    body = topview_user("male_95th", right_limitation=1.0)
    np.testing.assert_array_equal(body.joint_ranges(), UpperBody(right_arm_limitation()).joint_ranges())
    jp = body.joint_positions(body.neutral_q())
    upper_arm = np.linalg.norm(jp["left_elbow"] - jp["left_shoulder"])
    assert upper_arm == pytest.approx(BODY_SIZES["male_95th"].upper_arm_length_m)
    g = body_geometry(body, body.neutral_q())
    caps = body.part_capsule_batch(body.neutral_q()[None])
    k = list(g.label).index(PARTS.index("r_forearm"))
    np.testing.assert_allclose(g.a[0, k], caps["right_forearm"][0][0])
    assert g.radius_m[k] == caps["right_forearm"][2]
    # the eight parts' centres of a generated frame are the body's
    f, m = next(generate_frames(DatasetConfig(n_frames=1, body_sizes=("female_5th",), seed=1)))
    np.testing.assert_allclose(m.part_centres_m, topview_user("female_5th").part_centres(m.q[None])[0])

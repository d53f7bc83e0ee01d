"""Top-view frame generator: determinism, renderer correctness, ranges, labels."""

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.humans import BODY_SIZES, UpperBody, right_arm_limitation
from dressbot.perception.body_parts import extract_foreground
from dressbot.perception.topview_data import (
    HEAD_LABEL,
    PARTS,
    BodyGeometry,
    DatasetConfig,
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    generate_frames,
    hands_in_view,
    motion_angles,
    motion_poses,
    random_poses,
    topview_user,
)


def test_generator_is_deterministic_per_seed():
    a = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=5))]
    b = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=5))]
    c = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=6))]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.depth_m, y.depth_m)
        np.testing.assert_array_equal(x.rgb, y.rgb)
    assert not np.array_equal(a[0].depth_m, c[0].depth_m)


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


def test_right_limitation_narrows_only_the_right_arm():
    base, lim = topview_user(), topview_user(right_limitation=1.0)
    names = base.joint_names
    assert np.all(lim.joint_ranges()[:, 1] <= base.joint_ranges()[:, 1])
    assert lim.joint_ranges()[names.index("right_shoulder_flexion"), 1] == pytest.approx(math.radians(70))
    left = [i for i, n in enumerate(names) if n.startswith("left_")]
    np.testing.assert_array_equal(lim.joint_ranges()[left], base.joint_ranges()[left])
    q = motion_poses("C", 200, lim, np.random.default_rng(1))
    assert np.all(lim.within_ranges(q))
    assert q[:, names.index("right_shoulder_flexion")].max() <= math.radians(70) + 1e-12
    assert q[:, names.index("left_shoulder_flexion")].max() > math.radians(85)


def test_motions_differ_in_their_main_angle_and_hand_path():
    rng = np.random.default_rng(0)
    std = {m: motion_angles(m, 400, rng).std(axis=0) for m in "ABCD"}
    assert np.argmax(std["A"]) == 1  # left-right: horizontal angle
    assert np.argmax(std["B"]) == 3  # forward-backward: elbow
    assert np.argmax(std["C"]) == 0  # up-down: elevation
    assert std["D"][0] > 0.2 and std["D"][1] > 0.2  # circles: both
    body = topview_user()
    hand = {m: body.part_centres(motion_poses(m, 400, body, rng))[:, PARTS.index("l_hand")].std(axis=0)
            for m in "ABCD"}
    assert np.argmax(hand["A"]) == 1 and np.argmax(hand["C"]) == 2  # sideways; up-down
    assert hand["B"][1] < 0.5 * min(hand["B"][0], hand["B"][2])  # forward-back (and up), not sideways


def test_random_poses_are_in_range_in_view_and_seeded(camera):
    body = topview_user(right_limitation=0.5)
    q = random_poses(body, 300, np.random.default_rng(4), camera)
    assert q.shape == (300, body.n_joints)
    assert np.all(body.within_ranges(q)) and not np.any(body.arm_in_trunk(q))
    assert np.all(hands_in_view(body, q, camera))
    np.testing.assert_array_equal(q[:5], random_poses(body, 5, np.random.default_rng(4), camera))
    # they spread over the joint ranges (uniform sampling, then the view filter)
    i = body.joint_names.index("left_elbow_flexion")
    assert q[:, i].min() < math.radians(20) and q[:, i].max() > math.radians(130)


def test_bad_motion_rejected():
    with pytest.raises(InputError, match="motion"):
        list(generate_frames(DatasetConfig(n_frames=1, motion="E")))


def test_colour_labels_match_renderer_truth(camera, labeller, heads):
    K, T = camera.K(), camera.T_robot_camera()
    agree, kept = [], []
    for f, m in generate_frames(DatasetConfig(n_frames=4, seed=2)):
        _, fg = extract_foreground(f.depth_m, K, T, heads[m.body_size])
        L = labeller.label(f.rgb, fg)
        sel = L >= 0
        agree.append((L[sel] == f.label[sel]).mean())
        body = (f.label >= 0) & (f.label < HEAD_LABEL) & fg  # (an arm over the head is filtered with it)
        kept.append((sel & body).sum() / body.sum())
        assert np.mean(fg[f.label == HEAD_LABEL]) < 0.05  # the head is filtered out
    assert min(agree) > 0.99
    assert min(kept) > 0.9  # erosion/dilation drops only edges

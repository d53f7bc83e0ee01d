"""Top-view frame generator: determinism, renderer correctness, ranges, labels."""

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.perception.body_parts import extract_foreground
from dressbot.perception.topview_data import (
    HEAD_LABEL,
    ArmRanges,
    Capsules,
    DatasetConfig,
    TopViewCameraConfig,
    TopViewRenderer,
    UpperBody,
    generate_frames,
    motion_poses,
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
    caps = Capsules(centre[None, None], centre[None, None], np.array([0.1]), np.array([0]))
    f = r.render(caps, noise=False)
    H, W = cam.height, cam.width
    # the principal point is between pixels; the four centre pixels see the sphere at ~0.8 m
    z = f.depth_m[H // 2 - 1 : H // 2 + 1, W // 2 - 1 : W // 2 + 1]
    assert np.allclose(z, 0.8, atol=2e-4)
    # apparent radius: pixels hit ~ pi (f r / sqrt(d^2 - r^2))^2
    fpx = cam.K()[0, 0]
    expect = math.pi * (fpx * 0.1 / math.sqrt(0.9**2 - 0.1**2)) ** 2
    assert (f.label == 0).sum() == pytest.approx(expect, rel=0.02)


def test_numba_and_numpy_renderers_agree(camera):
    body = UpperBody()
    q = motion_poses("D", 3, ArmRanges(), np.random.default_rng(0))
    caps = body.capsules(q)
    fast, slow = TopViewRenderer(camera, fast=True), TopViewRenderer(camera, fast=False)
    for i in range(3):
        a, b = fast.render(caps, i, noise=False), slow.render(caps, i, noise=False)
        same = a.label == b.label
        assert same.mean() > 0.9999
        both = same & (a.label >= 0)
        np.testing.assert_allclose(a.depth_m[both], b.depth_m[both], atol=1e-5)


def test_right_limitation_narrows_only_the_right_arm():
    base = ArmRanges()
    lim = base.with_right_limitation(1.0)
    assert np.all(lim.array()[:4, 1] <= base.array()[:4, 1])
    assert lim.array()[0, 1] == pytest.approx(math.radians(45))
    np.testing.assert_array_equal(lim.array()[4:], base.array()[4:])
    q = motion_poses("C", 200, lim, np.random.default_rng(1))
    assert np.all(q[:, 0] <= math.radians(45) + 1e-12) and q[:, 4].max() > math.radians(90)


def test_motions_differ_in_their_main_joint():
    rng = np.random.default_rng(0)
    std = {m: motion_poses(m, 400, ArmRanges(), rng).std(axis=0) for m in "ABCD"}
    assert np.argmax(std["A"][4:8]) == 1  # left-right: horizontal angle
    assert np.argmax(std["B"][4:8]) == 3  # forward-backward: elbow
    assert np.argmax(std["C"][4:8]) == 0  # up-down: elevation
    assert std["D"][4] > 0.2 and std["D"][5] > 0.2  # circles: both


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
        body = (f.label >= 0) & (f.label < HEAD_LABEL)
        kept.append((sel & body).sum() / body.sum())
        assert np.mean(fg[f.label == HEAD_LABEL]) < 0.05  # the head is filtered out
    assert min(agree) > 0.99
    assert min(kept) > 0.9  # erosion/dilation drops only edges

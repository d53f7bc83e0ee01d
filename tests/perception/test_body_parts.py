"""Foreground, colour labels and joint extraction (seed 003, §III-A, Fig. 3) on synthetic top-view frames."""

import numpy as np

from dressbot.humans import BODY_PARTS
from dressbot.perception.body_parts import extract_foreground, extract_joints, sample_training_pixels
from dressbot.perception.part_labels import HEAD_LABEL, N_PARTS
from dressbot.tasks.jacket.dataset import DatasetConfig, generate_frames
from dressbot.tasks.jacket.topview import topview_user


def test_joint_extraction_error_within_bound(camera, heads):
    """With true labels, each joint is the visible surface's centroid: within 2.5 cm of it (mean error).

    Against the capsule-axis midpoint the error is larger by about the capsule radius (the camera sees
    the surface): median 5 cm; for a partly occluded arm part seen with >= 300 pixels the visible centroid
    moves along the axis but stays inside the part: within half its length + 6 cm (more than any arm
    radius or half hand breadth) of its midpoint.
    """
    K, T = camera.K(), camera.T_robot_camera()
    err_surf, err_axis, bound = [], [], []
    for f, m in generate_frames(DatasetConfig(n_frames=6, seed=4)):
        dep, fg = extract_foreground(f.depth_m, K, T, heads[m.body_size])
        L = np.where(fg, f.label, -1)
        est = extract_joints(L, dep, K, T)
        rays = np.linalg.inv(K)
        for k in range(N_PARTS):
            v, u = np.nonzero(L == k)
            if v.size < 300:
                continue
            z = dep[v, u]
            pc = (rays @ np.stack([u, v, np.ones_like(u)])).T * z[:, None]
            surf = pc.mean(axis=0) @ T[:3, :3].T + T[:3, 3]
            err_surf.append(np.linalg.norm(est.p_robot_m[k] - surf))
            if k >= 2:  # arm parts; a shoulder part's centroid lies on the trunk, ~10 cm from the joint
                a, b, _ = topview_user(m.body_size).part_capsule_batch(m.q[None])[BODY_PARTS[k]]
                err_axis.append(np.linalg.norm(est.p_robot_m[k] - m.part_centres_m[k]))
                bound.append(0.5 * np.linalg.norm(b[0] - a[0]) + 0.06)
    assert len(err_surf) > 20
    assert np.mean(err_surf) < 0.025
    assert np.median(err_axis) < 0.05
    assert np.all(np.array(err_axis) < np.array(bound))  # a partly occluded part: its centroid moves along it


def test_missing_parts_are_nan_and_sampling_is_balanced():
    L = -np.ones((50, 60), np.int64)
    L[10:20, 10:20] = 2
    L[30:32, 30:31] = 5  # 2 pixels: fewer than min_pixels
    D = np.where(L >= 0, 1.0, 0.0)
    K = np.array([[500.0, 0, 30], [0, 500, 25], [0, 0, 1]])
    est = extract_joints(L, D, K, np.eye(4))
    assert np.all(np.isfinite(est.p_robot_m[2])) and np.isnan(est.p_robot_m[5]).all()
    np.testing.assert_allclose(est.uv_px[2], [14.5, 14.5])
    r, c, y = sample_training_pixels(L, 63, np.random.default_rng(0))
    assert np.bincount(y, minlength=8)[2] == 63 and np.bincount(y, minlength=8)[5] == 63
    assert np.all(L[r, c] == y)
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


def test_foreground_equals_the_per_pixel_definition(camera, heads):
    """The foreground tests every pixel's robot-frame point (points_robot) against the floor, the workspace
    box and the head cylinder; the extraction computes the last two only where the first passes."""
    from dressbot.perception.body_parts import ForegroundConfig, points_robot

    K, T, c = camera.K(), camera.T_robot_camera(), ForegroundConfig()
    for f, m in generate_frames(DatasetConfig(n_frames=4, seed=11)):
        for head in (heads[m.body_size], None):
            P = points_robot(f.depth_m, K, T)
            fg = (f.depth_m > 0) & (P[..., 2] > c.floor_z_m + c.min_height_above_floor_m)
            fg &= np.all((P >= np.array(c.box_min_m)) & (P <= np.array(c.box_max_m)), axis=-1)
            if head is not None:
                r = np.hypot(P[..., 0] - head.xy_m[0], P[..., 1] - head.xy_m[1])
                fg &= ~((r < head.radius_m + c.head_radius_margin_m) & (P[..., 2] > head.z_min_m))
            dep, got = extract_foreground(f.depth_m, K, T, head)
            np.testing.assert_array_equal(got, fg)
            np.testing.assert_array_equal(dep, np.where(fg, f.depth_m, 0).astype(np.float32))
            assert fg.sum() > 1000


def test_counting_median_equals_numpy_median():
    from dressbot.perception.body_parts import _median_of_halves

    rng = np.random.default_rng(0)
    for _ in range(3000):
        a = rng.integers(0, int(rng.integers(1, 1500)), int(rng.integers(1, 400)))
        assert _median_of_halves(a) == np.median(a)
        dev = np.abs(a - np.median(a))
        assert _median_of_halves((2 * dev).astype(np.int64)) / 2.0 == np.median(dev)

"""Joint extraction from per-pixel labels (seed 003, Fig. 3) on synthetic frames."""

import numpy as np

from dressbot.perception.body_parts import extract_foreground, extract_joints, sample_training_pixels
from dressbot.perception.topview_data import N_PARTS, DatasetConfig, generate_frames


def test_joint_extraction_error_within_bound(camera, heads):
    """With true labels, each joint is the visible surface's centroid: within 2.5 cm of it (mean error).

    Against the capsule-axis midpoint the error is larger by about the capsule radius (the camera sees
    the surface): median 5 cm, at most 15 cm for partly occluded arm parts seen with >= 300 pixels.
    """
    K, T = camera.K(), camera.T_robot_camera()
    err_surf, err_axis = [], []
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
                err_axis.append(np.linalg.norm(est.p_robot_m[k] - m.part_centres_m[k]))
    assert len(err_surf) > 20
    assert np.mean(err_surf) < 0.025
    assert np.median(err_axis) < 0.05
    assert np.max(err_axis) < 0.15  # a partly occluded part: its visible centroid moves along the axis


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

"""Clearance field of a mask: exact near the obstacles, a lower bound elsewhere, and motion checks."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.planning.clearance import NEAR_PX, ClearanceField
from dressbot.planning.image_planner import OpeningObject


def _brute_clearance(mask, P):
    """Distance of points (n, 2) from the union of the obstacle pixels' squares and the image's outside."""
    H, W = mask.shape
    I, J = np.nonzero(mask)
    ex = np.maximum(np.abs(P[:, None, 0] - J[None]) - 0.5, 0.0)
    ey = np.maximum(np.abs(P[:, None, 1] - I[None]) - 0.5, 0.0)
    d_sq = np.sqrt(ex**2 + ey**2).min(axis=1) if len(I) else np.full(len(P), np.inf)
    d_box = np.minimum.reduce([P[:, 0] + 0.5, W - 0.5 - P[:, 0], P[:, 1] + 0.5, H - 0.5 - P[:, 1]])
    return np.minimum(d_sq, d_box)


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(4)
    mask = rng.random((40, 50)) < 0.05
    mask[12:18, 6:30] = True
    mask[25:38, 35:40] = True
    return mask, ClearanceField(mask)


def test_point_clearance_is_exact_near_obstacles_and_a_lower_bound_everywhere(scene):
    mask, field = scene
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(-1.0, 50.0, 30000), rng.uniform(-1.0, 40.0, 30000)])
    c, d = field.point_clearance_px(P), _brute_clearance(mask, P)
    free = d > 0
    assert np.all((c > 0) == free)
    assert np.all(c[free] <= d[free] + 1e-9)
    near = free & (d < NEAR_PX - 1e-6)
    assert near.sum() > 1000
    assert np.allclose(c[near], d[near], atol=1e-9)
    # far away the bound loses at most the pixel geometry
    assert np.all(d[free] - c[free] < 1.5)


def test_positive_clearance_means_both_points_round_to_free_pixels(scene):
    mask, field = scene
    offset = np.array([2.3, -1.7])
    obj = OpeningObject(mask, offset)
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(0, 49, 20000), rng.uniform(0, 39, 20000)])
    c = field.opening_clearance_px(X, offset)
    assert all(obj.valid(*x) for x in X[c > 0])
    assert sum(obj.valid(*x) for x in X[c <= 0]) < 0.01 * np.sum(c <= 0)  # only on square boundaries


def test_motion_check_never_passes_a_collision_and_passes_clear_motions(scene):
    mask, field = scene
    offset = np.array([1.5, 0.8])
    margin = 0.01
    rng = np.random.default_rng(2)
    free_checked = clear_rejected = 0
    for _ in range(1500):
        a, b = rng.uniform([0, 0], [49, 39]), rng.uniform([0, 0], [49, 39])
        b = a + (b - a) * min(1.0, 8.0 / max(np.linalg.norm(b - a), 1e-9))
        t = np.linspace(0.0, 1.0, int(np.linalg.norm(b - a) / 0.005) + 2)[:, None]
        X = a + t * (b - a)
        # exact near the obstacles (checked against brute force above), which is where the minimum matters
        dense = field.opening_clearance_px(X, offset).min()
        if field.opening_clearance_px(np.stack([a, b]), offset).min() < margin:
            continue
        ok = field.motion_free(a, b, offset, margin)
        if ok:
            free_checked += 1
            assert dense >= margin - 1e-9
        elif dense > margin + 0.01:  # within 0.01 of the margin the dense sampling may miss the minimum
            clear_rejected += 1
    assert free_checked > 100
    assert clear_rejected == 0


def test_convex_corners_and_pinches():
    m = np.zeros((6, 6), dtype=bool)
    m[1:3, 1:3] = True  # a 2x2 block: four convex corners
    pos, side, kind = ClearanceField(m).convex_corners()
    got = {(tuple(p), tuple(s)) for p, s in zip(pos, side, strict=True)}
    assert got == {((0.5, 0.5), (-1.0, -1.0)), ((2.5, 0.5), (1.0, -1.0)), ((0.5, 2.5), (-1.0, 1.0)),
                   ((2.5, 2.5), (1.0, 1.0))}
    assert np.all(kind == 1)
    m = np.zeros((6, 6), dtype=bool)
    m[2, 2] = m[3, 3] = True  # two pixels touching at a corner: the pinch is listed once per free side
    pos, side, kind = ClearanceField(m).convex_corners()
    pinch = pos[kind < 0]
    assert len(pinch) == 2 and np.all(pinch == (2.5, 2.5))
    assert {tuple(s) for s in side[kind < 0]} == {(1.0, -1.0), (-1.0, 1.0)}


def test_bad_mask_is_rejected():
    with pytest.raises(InputError, match="obstacle_mask"):
        ClearanceField(np.zeros(5, dtype=bool))

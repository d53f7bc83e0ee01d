"""Shortening a free path of the opening object: never longer, still free, taut against the corners."""

from __future__ import annotations

import numpy as np
from rect_geometry import assert_valid_dense, exact_length, mask_of

from dressbot.planning.clearance import ClearanceField
from dressbot.planning.path_shortening import shorten_path


def _length(W):
    return float(np.sum(np.linalg.norm(np.diff(W, axis=0), axis=1)))


def test_a_zigzag_around_two_boxes_becomes_the_shortest_path_of_its_class():
    boxes = [(20, 60, 30, 40), (40, 80, 60, 70)]
    mask = mask_of((100, 100), boxes)
    offset = np.array([0.0, 2.0])
    field = ClearanceField(mask)
    # a free but wasteful path: below the first box, above the second (the shortest class here)
    W = np.array([[10.0, 50.0], [20.0, 75.0], [35.0, 70.0], [45.0, 66.0], [52.0, 50.0], [55.0, 30.0],
                  [65.0, 28.0], [75.0, 35.0], [90.0, 50.0]])
    assert all(field.motion_free(a, b, offset, 0.01) for a, b in zip(W[:-1], W[1:], strict=True))
    out = shorten_path(field, W, offset, 0.01)
    assert np.allclose(out[0], W[0]) and np.allclose(out[-1], W[-1])
    assert_valid_dense(mask, out, offset)
    exact = exact_length(boxes, mask.shape, W[0], W[-1], offset)
    assert exact - 1e-9 <= _length(out) <= exact * 1.001
    assert _length(out) < _length(W)


def test_never_longer_and_free_on_random_free_paths():
    rng = np.random.default_rng(5)
    mask = rng.random((60, 60)) < 0.03
    offset = np.array([1.2, -0.7])
    field = ClearanceField(mask)
    done = 0
    for _ in range(200):
        W = np.cumsum(rng.uniform(-4, 4, (8, 2)), axis=0) + 30.0
        if not all(field.motion_free(a, b, offset, 0.01) for a, b in zip(W[:-1], W[1:], strict=True)):
            continue
        out = shorten_path(field, W, offset, 0.01)
        assert _length(out) <= _length(W) + 1e-9
        assert all(field.motion_free(a, b, offset, 0.01) for a, b in zip(out[:-1], out[1:], strict=True))
        assert_valid_dense(mask, out, offset, step_px=0.05)
        done += 1
    assert done > 10

"""The exact shortest path of the opening object (visibility graph over the mask's corners)."""

from __future__ import annotations

import numpy as np
import pytest
from rect_geometry import assert_touches_at_most, exact_length, mask_of

from dressbot.core.errors import PlanningError
from dressbot.planning.visibility import shortest_opening_path


@pytest.mark.parametrize("trial", range(8))
def test_agrees_with_the_rectangles_visibility_graph(trial):
    rng = np.random.default_rng(trial)
    shape = (50, 70)
    boxes = []
    for _ in range(3):
        r0, c0 = int(rng.integers(0, 40)), int(rng.integers(0, 60))
        boxes.append((r0, min(r0 + int(rng.integers(2, 25)), 50), c0, min(c0 + int(rng.integers(2, 20)), 70)))
    mask = mask_of(shape, boxes)
    offset = rng.uniform(-3.0, 3.0, 2)
    for _ in range(200):
        s, g = rng.uniform([0, 0], [69, 49]), rng.uniform([0, 0], [69, 49])
        try:
            W, length = shortest_opening_path(mask, s, g, offset)
        except PlanningError:
            continue
        break
    assert length == pytest.approx(exact_length(boxes, shape, s, g, offset), abs=1e-6)
    assert np.allclose(W[0], s) and np.allclose(W[-1], g)
    assert_touches_at_most(mask, W, offset)


def test_a_pinch_of_two_diagonal_pixels_is_closed():
    mask = np.zeros((20, 20), dtype=bool)
    mask[0:10, 0:10] = True
    mask[10:20, 10:20] = True  # the two free quadrants meet only at the corner (9.5, 9.5)
    with pytest.raises(PlanningError, match="not reachable"):
        shortest_opening_path(mask, (15.0, 4.0), (4.0, 15.0), (0.0, 0.0))
    # a path may still wrap the pinch corner on one side
    W, length = shortest_opening_path(mask, (15.0, 4.0), (15.0, 9.0), (0.0, 0.0))
    assert length == pytest.approx(5.0)


def test_start_in_collision_is_rejected():
    mask = mask_of((20, 20), [(5, 15, 5, 15)])
    with pytest.raises(PlanningError, match="start_px"):
        shortest_opening_path(mask, (10.0, 10.0), (1.0, 1.0), (0.0, 0.0))

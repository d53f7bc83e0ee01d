"""BiRRTstar, the default image-space planner of the opening object (seed 000 §III-D).

Paths are checked against the mask itself (the pixel-rounding validity of ``OpeningObject``) at a
sub-pixel spacing, for both points of the object; optimality against a shortest path computed here
from the rectangles' corners (a visibility graph), independently of the planner's code.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rect_geometry import assert_valid_dense, exact_length, mask_of

from dressbot.core.errors import InputError, PlanningError
from dressbot.planning.image_planner import ImagePlannerConfig, OpeningObject, plan_opening_path

GLOVE_DATA = Path(__file__).parents[1] / "glove" / "data"
# rectangles as pixel index ranges (row0, row1, col0, col1), half open
TWO_BOXES_481 = [(100, 300, 150, 200), (200, 400, 280, 330)]


def _saved_problem(name):
    d = np.load(GLOVE_DATA / name)
    mask = np.unpackbits(d["mask_bits"])[: int(np.prod(d["shape"]))].reshape(d["shape"]).astype(bool)
    return mask, d["start_px"], d["goal_px"], d["offset_px"]


def test_two_boxes_481_is_within_2_percent_of_the_exact_shortest_path_and_valid():
    mask = mask_of((481, 481), TWO_BOXES_481)
    start, goal, offset = (60.0, 240.0), (420.0, 240.0), (0.0, 6.0)
    exact = exact_length(TWO_BOXES_481, mask.shape, start, goal, offset)
    for seed in range(3):
        path = plan_opening_path(mask, start, goal, offset, seed=seed)
        assert_valid_dense(mask, path, offset)
        assert exact - 1e-6 <= path.length_px <= 1.02 * exact


@pytest.mark.parametrize("trial", range(6))
def test_random_boxes_within_2_percent_of_exact(trial):
    rng = np.random.default_rng(100 + trial)
    shape = (90, 120)
    boxes = []
    for _ in range(4):
        r0, c0 = int(rng.integers(5, 70)), int(rng.integers(10, 100))
        boxes.append((r0, min(r0 + int(rng.integers(5, 35)), 90), c0, min(c0 + int(rng.integers(3, 12)), 120)))
    mask = mask_of(shape, boxes)
    offset = rng.uniform(-4.0, 4.0, 2)
    obj = OpeningObject(mask, offset)
    while True:  # a start on the left and a goal on the right, both valid with a margin
        start, goal = rng.uniform([6, 6], [25, 84]), rng.uniform([95, 6], [114, 84])
        if obj.valid(*start) and obj.valid(*goal) and not obj.segment_valid(start, goal):
            break
    exact = exact_length(boxes, shape, start, goal, offset)
    if not np.isfinite(exact):
        with pytest.raises(PlanningError):
            plan_opening_path(mask, start, goal, offset, seed=trial)
        return
    path = plan_opening_path(mask, start, goal, offset, seed=trial)
    assert_valid_dense(mask, path, offset)
    assert exact - 1e-6 <= path.length_px <= 1.02 * exact
    assert np.allclose(path.waypoints_px[0], start) and np.allclose(path.waypoints_px[-1], goal)


@pytest.mark.parametrize("name", ["narrow_channel_problem.npz", "aorrtc_segfault_problem.npz"])
def test_recorded_glove_problems_are_solved_validly_for_every_seed(name):
    """The finger-channel problem (the object straddles the ring finger and slides along it) and the
    problem that crashed OMPL 2.0.1's AORRTC, with the glove's budget, for several seeds."""
    from dressbot.tasks.glove.config import PlannerConfig

    mask, start, goal, offset = _saved_problem(name)
    pc = PlannerConfig()
    cfg = ImagePlannerConfig(planner="BiRRTstar", iterations=pc.iterations, refine_iterations=pc.refine_iterations,
                             range_px=pc.range_px)
    lengths = []
    for seed in range(4):
        path = plan_opening_path(mask, start, goal, offset, cfg, seed=seed)
        assert_valid_dense(mask, path, offset)
        assert path.length_px >= path.straight_px
        lengths.append(path.length_px)
    # the homotopy class of the shortest path is found every time: the lengths agree to a fraction of a pixel
    assert max(lengths) - min(lengths) < 0.01 * min(lengths)


def test_deterministic_by_seed():
    """The same seed repeats the search and the path exactly; another seed searches differently (the
    shortened paths may still coincide: they are pulled onto the same corners)."""
    from dressbot.planning.birrt_star import birrt_star
    from dressbot.planning.image_planner import clearance_field

    mask = mask_of((481, 481), TWO_BOXES_481)
    args = (mask, (60.0, 240.0), (420.0, 240.0), (0.0, 6.0))
    a = plan_opening_path(*args, seed=7)
    b = plan_opening_path(*args, seed=7)
    assert np.array_equal(a.waypoints_px, b.waypoints_px)
    kw = dict(iterations=20000, refine_iterations=200, range_px=25.0, margin_px=0.01)
    runs = [birrt_star(clearance_field(mask), *args[1:], seed=s, **kw) for s in (7, 7, 8, 9)]
    assert runs[0].first_iteration == runs[1].first_iteration
    assert np.array_equal(runs[0].waypoints_px, runs[1].waypoints_px)
    assert len({r.first_iteration for r in runs[1:]}) > 1


def test_iteration_budgets_not_wall_time_end_the_search():
    from dressbot.planning.birrt_star import birrt_star
    from dressbot.planning.image_planner import clearance_field

    mask = mask_of((481, 481), TWO_BOXES_481)
    field = clearance_field(mask)
    args = (field, (60.0, 240.0), (420.0, 240.0), (0.0, 6.0))
    for refine in (0, 500):
        res = birrt_star(*args, iterations=20000, refine_iterations=refine, range_px=25.0, seed=3, margin_px=0.01)
        assert res.first_iteration > 0 and res.iterations == res.first_iteration + refine
    res = birrt_star(*args, iterations=300, refine_iterations=None, range_px=25.0, seed=3, margin_px=0.01)
    assert res.iterations == 300


def test_unreachable_goal_is_a_planning_error():
    mask = np.zeros((100, 100), dtype=bool)
    mask[30:70, 30:70] = True
    mask[40:60, 40:60] = False  # a pocket closed on every side
    with pytest.raises(PlanningError, match="no path within 2000 iterations"):
        plan_opening_path(mask, (10.0, 10.0), (50.0, 50.0), (0.0, 2.0), ImagePlannerConfig(iterations=2000))


def test_start_or_goal_in_collision_is_a_planning_error_naming_it():
    mask = mask_of((120, 160), [(0, 90, 75, 85)])
    with pytest.raises(PlanningError, match="start_px"):
        plan_opening_path(mask, (80.0, 40.0), (120.0, 40.0), (0.0, 6.0))
    with pytest.raises(PlanningError, match="goal_px"):
        plan_opening_path(mask, (40.0, 40.0), (78.0, 40.0), (0.0, 6.0))
    # one point of the object outside the image
    with pytest.raises(PlanningError, match="start_px"):
        plan_opening_path(mask, (40.0, 2.0), (120.0, 40.0), (0.0, 6.0))


def test_start_grazing_the_silhouette_plans_with_a_smaller_margin():
    """A start valid for the mask but closer to it than the margin is accepted (the margin shrinks)."""
    mask = mask_of((120, 160), [(0, 90, 75, 85)])
    start = (74.5 - 6.0 - 0.004, 40.0)  # the right point 0.004 px from the finger's left edge
    path = plan_opening_path(mask, start, (120.0, 40.0), (6.0, 0.0), seed=1)
    assert_valid_dense(mask, path, (6.0, 0.0))


def test_bad_configuration_is_rejected():
    with pytest.raises(InputError, match="margin_px"):
        ImagePlannerConfig(margin_px=0.0).validate()
    with pytest.raises(InputError, match="range_px"):
        ImagePlannerConfig(range_px=0.0).validate()
    with pytest.raises(InputError, match="planner"):
        ImagePlannerConfig(planner="PRM").validate()  # type: ignore[arg-type]

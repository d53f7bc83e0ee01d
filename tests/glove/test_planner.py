"""Image-space opening-object planner (OMPL)."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError, PlanningError
from dressbot.planning.image_planner import ImagePlannerConfig, OpeningObject, densify, plan_opening_path


def _wall_mask() -> np.ndarray:
    m = np.zeros((120, 160), dtype=bool)
    m[0:90, 75:85] = True  # a finger hanging from the top
    return m


@pytest.mark.parametrize("planner", ["AORRTC", "RRTstar"])
def test_path_is_collision_free_for_both_points_and_not_shorter_than_straight(planner):
    mask = _wall_mask()
    offset = np.array([0.0, 6.0])
    cfg = ImagePlannerConfig(planner=planner, iterations=1500)
    path = plan_opening_path(mask, (40.0, 40.0), (120.0, 40.0), offset, cfg, seed=3)
    obj = OpeningObject(mask, offset)
    dense = densify(path.waypoints_px, 0.5)
    assert all(obj.valid(*p) for p in dense)
    assert path.length_px >= path.straight_px - 1e-9
    assert np.allclose(path.waypoints_px[0], (40, 40)) and np.allclose(path.waypoints_px[-1], (120, 40))
    # the wall forces a detour below it
    assert path.waypoints_px[:, 1].max() > 90


def test_straight_line_when_free():
    mask = np.zeros((50, 50), dtype=bool)
    path = plan_opening_path(mask, (5.0, 5.0), (40.0, 30.0), (2.0, 0.0))
    assert len(path.waypoints_px) == 2 and path.length_px == pytest.approx(path.straight_px)


def test_deterministic_by_seed_and_seed_zero_accepted():
    mask = _wall_mask()
    a = plan_opening_path(mask, (40.0, 40.0), (120.0, 40.0), (0.0, 6.0), seed=0)
    b = plan_opening_path(mask, (40.0, 40.0), (120.0, 40.0), (0.0, 6.0), seed=0)
    assert np.array_equal(a.waypoints_px, b.waypoints_px)


def test_start_in_collision_is_rejected():
    mask = _wall_mask()
    with pytest.raises(PlanningError):
        plan_opening_path(mask, (80.0, 40.0), (120.0, 40.0), (0.0, 6.0))


def test_opening_straddling_a_finger_is_valid_but_a_point_on_it_is_not():
    mask = _wall_mask()
    across = OpeningObject(mask, (8.0, 0.0))  # points at u = 72 and 88, the finger is 75..84
    along = OpeningObject(mask, (0.0, 8.0))
    assert across.valid(80.0, 40.0)
    assert not along.valid(80.0, 40.0)


def test_aorrtc_problem_that_crashed_ompl_2_0_1_is_solved():
    """The image problem of a MuJoCo Table I trial (seed 5) on which OMPL 2.0.1's AORRTC dereferenced an
    empty neighbour set when planning in pixels (ompl/ompl PR #1413). Run in a child process so that a
    regression fails this test instead of killing the test session."""
    import subprocess
    import sys
    from pathlib import Path

    data = Path(__file__).parent / "data" / "aorrtc_segfault_problem.npz"
    code = f"""
import numpy as np
from dressbot.planning.image_planner import ImagePlannerConfig, OpeningObject, densify, plan_opening_path
d = np.load({str(data)!r})
mask = np.unpackbits(d["mask_bits"])[: int(np.prod(d["shape"]))].reshape(d["shape"]).astype(bool)
path = plan_opening_path(mask, d["start_px"], d["goal_px"], d["offset_px"], ImagePlannerConfig(planner="AORRTC"),
                         seed=int(d["seed"]))
obj = OpeningObject(mask, d["offset_px"])
assert all(obj.valid(*p) for p in densify(path.waypoints_px, 0.5))
print(path.length_px, path.straight_px)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"planner process ended with {proc.returncode}: {proc.stderr[-2000:]}"
    length, straight = (float(x) for x in proc.stdout.split())
    assert length >= straight


def _saved_problem(name):
    from pathlib import Path

    d = np.load(Path(__file__).parent / "data" / name)
    mask = np.unpackbits(d["mask_bits"])[: int(np.prod(d["shape"]))].reshape(d["shape"]).astype(bool)
    return mask, d["start_px"], d["goal_px"], d["offset_px"]


def test_narrow_channel_along_a_finger_is_solved_with_a_search_budget_and_short_refinement():
    """A MuJoCo Table I problem (seed 17, ring finger): the opening object straddles the finger and must
    slide along it past the tip. AORRTC needs far more iterations to find its first path here than to
    refine it; the glove planner gets a long search budget and a short refinement."""
    from dressbot.tasks.glove.config import PlannerConfig

    mask, start, goal, offset = _saved_problem("narrow_channel_problem.npz")
    pc = PlannerConfig()
    cfg = ImagePlannerConfig(planner="AORRTC", iterations=pc.iterations, refine_iterations=pc.refine_iterations)
    obj = OpeningObject(mask, offset)
    lengths = []
    for seed in range(1, 6):
        path = plan_opening_path(mask, start, goal, offset, cfg, seed=seed)
        assert all(obj.valid(*p) for p in densify(path.waypoints_px, 0.5))
        assert path.length_px >= path.straight_px
        lengths.append(path.length_px)
    again = plan_opening_path(mask, start, goal, offset, cfg, seed=3)
    assert again.length_px == lengths[2]


def test_negative_refine_budget_is_rejected():
    with pytest.raises(InputError, match="refine_iterations"):
        ImagePlannerConfig(refine_iterations=-1).validate()

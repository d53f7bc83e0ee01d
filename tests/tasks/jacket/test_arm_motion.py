"""The arm-distance schedule never accepts a joint path closer than the margin."""

import numpy as np
import pytest

from dressbot.control.trajectory import minimum_jerk
from dressbot.tasks.jacket.arm_motion import safe_schedule


def _fake_distance(ql, qr):
    """Two points on a line: the left arm at q_left[0], the right one at q_right[0] (distance |a - b|)."""
    return abs(float(ql[0]) - float(qr[0]))


@pytest.mark.parametrize("seed", range(20))
def test_schedule_keeps_the_margin_on_the_whole_path(seed):
    rng = np.random.default_rng(seed)
    q = {"left": rng.uniform(-1, 1, 7), "right": rng.uniform(-1, 1, 7)}
    ql, qr = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    sched, d = safe_schedule(_fake_distance, q, ql, qr, 0.2)
    if sched is None:
        return
    cur = dict(q)
    for movers in sched:
        goal = {"left": ql if "left" in movers else cur["left"], "right": qr if "right" in movers else cur["right"]}
        for s in np.linspace(0, 1, 101):
            a = cur["left"] + minimum_jerk(s) * (goal["left"] - cur["left"])
            b = cur["right"] + minimum_jerk(s) * (goal["right"] - cur["right"])
            assert _fake_distance(a, b) >= 0.2 - 0.02  # checked on 11 samples per leg; 101 here
        cur = goal
    assert d >= 0.2


def test_schedule_prefers_moving_together_and_reports_the_best_failure():
    q = {"left": np.array([1.0]), "right": np.array([0.0])}
    sched, d = safe_schedule(_fake_distance, q, np.array([2.0]), np.array([0.5]), 0.2)
    assert sched == [("left", "right")] and d == pytest.approx(1.0)  # |1 + s - 0.5 s| >= 1 on the path
    # the left arm passes through the (still) right one in every order: no schedule; the best order's
    # path distance is returned (|1 - 2 s| is 0 at the sample s = minimum_jerk(0.5) = 0.5)
    sched, d = safe_schedule(_fake_distance, q, np.array([-1.0]), np.array([0.0]), 0.2)
    assert sched is None and d == pytest.approx(0.0, abs=1e-12)

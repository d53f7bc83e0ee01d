"""The arm-distance schedule never accepts a joint path closer than the margin; the user's reach."""

import numpy as np
import pytest

from dressbot.perception.topview_data import topview_user
from dressbot.tasks.jacket.trial import _min_jerk, _safe_schedule, _segment_distance, user_reach


def test_segment_distance_reference_values():
    z = np.zeros(3)
    assert _segment_distance(z, np.array([1.0, 0, 0]), np.array([0.5, 1.0, 0]), np.array([0.5, 2.0, 0])) == \
        pytest.approx(1.0)
    assert _segment_distance(z, np.array([1.0, 0, 0]), np.array([0.5, -1.0, 1.0]), np.array([0.5, 1.0, 1.0])) == \
        pytest.approx(1.0)
    assert _segment_distance(z, np.array([1.0, 0, 0]), np.array([2.0, 0, 0]), np.array([3.0, 0, 0])) == \
        pytest.approx(1.0)


class _FakeGeometry:
    """Two points on a line: the left arm at q_left[0], the right one at q_right[0] (distance |a - b|)."""

    def distance(self, ql, qr):
        return abs(float(ql[0]) - float(qr[0]))


@pytest.mark.parametrize("seed", range(20))
def test_schedule_keeps_the_margin_on_the_whole_path(seed):
    rng = np.random.default_rng(seed)
    geo = _FakeGeometry()
    q = {"left": rng.uniform(-1, 1, 7), "right": rng.uniform(-1, 1, 7)}
    ql, qr = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    sched, d = _safe_schedule(geo, q, ql, qr, 0.2)
    if sched is None:
        return
    cur = dict(q)
    for movers in sched:
        goal = {"left": ql if "left" in movers else cur["left"], "right": qr if "right" in movers else cur["right"]}
        for s in np.linspace(0, 1, 101):
            a = cur["left"] + _min_jerk(s) * (goal["left"] - cur["left"])
            b = cur["right"] + _min_jerk(s) * (goal["right"] - cur["right"])
            assert geo.distance(a, b) >= 0.2 - 0.02  # checked on 11 samples per leg; 101 here
        cur = goal
    assert d >= 0.2


def test_user_reach_respects_ranges_and_limitation():
    healthy, limited = topview_user(), topview_user(right_limitation=1.0)
    arm = np.radians([30, 30, 0, 30])
    q0 = healthy.q_from_arm_angles(arm, arm)
    assert limited.within_ranges(q0)
    high_q = healthy.q_from_arm_angles(arm, np.radians([120, 30, 0, 10]))
    high = healthy.part_centres(high_q)[0, 7]  # the right hand of an arm raised high in front
    ok = user_reach(healthy, q0, high, "right")
    lim = user_reach(limited, q0, high, "right")
    assert ok["residual_m"] < 0.02
    assert lim["residual_m"] > 0.1
    assert limited.within_ranges(lim["q"])
    left = [i for i, n in enumerate(limited.joint_names) if n.startswith("left_")]
    np.testing.assert_array_equal(lim["q"][left], q0[left])  # the other arm does not move
    # the left upper arm's armhole point (35 % from the shoulder) goes to a ring it can reach
    pts = healthy.points(healthy.q_from_arm_angles(np.radians([15, -20, 0, 30]), arm))
    ring = pts["left_shoulder"] + 0.35 * (pts["left_elbow"] - pts["left_shoulder"])
    back = user_reach(healthy, q0, ring, "left", with_part="upper_arm")
    assert back["residual_m"] < 0.01

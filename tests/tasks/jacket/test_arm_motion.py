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


# ---------------------------------------------------------------- clearance from the user (issue 12)
def _user(seed: int = 0):
    from dressbot.tasks.jacket.topview import topview_user
    from dressbot.tasks.jacket.trial import TrialConfig
    from dressbot.tasks.jacket.user import relaxed_pose

    cfg = TrialConfig(mode="naive")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 31]))  # as run_trial draws the start posture
    body = topview_user(cfg.body_size, 0.0)
    return body, relaxed_pose(body, rng, cfg.start_jitter_deg)


def test_the_user_collides_by_default():
    import re

    from dressbot.tasks.jacket.user import user_mjcf

    body, _ = _user()
    xml = user_mjcf(body, (0.0, 0.0, 0.93))
    # every geom of the user is in the person collision class (humans: contype 4), none visual only
    assert xml.count("<geom") == len(re.findall(r'contype="4"', xml)) == 12


def test_skin_distance_is_the_exact_distance_to_the_user_geoms():
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.tasks.jacket.arm_motion import UserClearance

    body, q = _user()
    uc = UserClearance(ArmLinkDistance("baxter"), body, q)
    g = body.posed_geoms(q[None])
    head = g.names.index("head")
    top = g.p_m[0, head] + np.array([0.0, 0.0, g.size_m[head, 0]])
    torso = g.names.index("torso")
    behind = g.p_m[0, torso] - (g.size_m[torso, 0] + 0.2) * g.R[0, torso][:, 0]  # 20 cm off the back's face
    d = uc.skin_distance(np.array([top + [0.0, 0.0, 0.1], top - [0.0, 0.0, 0.02], behind]))
    assert d[0] == pytest.approx(0.1, abs=1e-9)  # 10 cm above the top of the head
    assert d[1] == pytest.approx(-0.02, abs=1e-9)  # 2 cm inside it
    assert d[2] == pytest.approx(0.2, abs=1e-9)


def _naive_step_1():  # type: ignore[no-untyped-def]
    """Baxter at the jacket's start pose, user 0's naive plan, its step 1 and the step's IK goals."""
    from dressbot.control.ik import IKConfig
    from dressbot.sim import KinematicRobot
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.tasks.jacket.arm_motion import UserClearance, step_goals
    from dressbot.tasks.jacket.plan import plan_table1
    from dressbot.tasks.jacket.scene import START_Q

    body, q = _user(0)
    robot = KinematicRobot("baxter")
    for name, qq in START_Q.items():
        robot.sim.teleport(name, np.asarray(qq))
    plan = plan_table1(body.part_centres(q[None])[0], None, None, "naive")
    step = plan.steps[0]
    return robot, plan, step, UserClearance(ArmLinkDistance("baxter"), body, q), step_goals(robot, step, IKConfig())


def test_the_first_move_of_trial_seed_0_goes_around_the_user():
    """Main before issue 12: step 1's direct joint path from the start pose to the left shoulder area
    sweeps the left gripper through the user's raised left arm (75 N at 1.76 s with the user colliding).
    The planned motion goes over a via point instead, and every leg keeps the clearance (the last one as
    close as the shoulder-area goal itself)."""
    from dressbot.control.ik import IKConfig
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.tasks.jacket.arm_motion import (
        USER_CLEARANCE_M,
        VIA_TOLERANCE_M,
        plan_step_motion,
    )
    from dressbot.tasks.jacket.scene import START_Q

    robot, plan, step, uc, goals = _naive_step_1()
    q0 = np.asarray(START_Q["left"])
    assert uc.path_distance("left", q0, goals.q_rad["left"], samples=41) < 0.0  # the direct path: into the user
    links = ArmLinkDistance("baxter", first_link=2)
    motion = plan_step_motion(robot, plan, step, goals, lambda a, b: links.distance({"left": a, "right": b}),
                              0.12, IKConfig(), uc)
    assert motion.via and "left" in motion.via[0]
    path = [q0, *[v["left"] for v in motion.via if "left" in v], motion.goals["left"]]
    legs = [uc.path_distance("left", a, b, samples=41) for a, b in zip(path[:-1], path[1:], strict=True)]
    assert min(legs[:-1]) >= USER_CLEARANCE_M - 0.01  # 11 samples planned, 41 checked
    assert legs[-1] >= min(USER_CLEARANCE_M, uc.arm_distance("left", motion.goals["left"])) - VIA_TOLERANCE_M - 0.01


def test_an_arm_pulling_the_armhole_along_the_arm_takes_no_via_point():
    """Steps 3-5 (fifth session): the right gripper pulls the armhole along the user's arm, so a via point
    above the user would lift the armhole off the arm; an arm named in ``along_arm`` goes straight to its
    goal even where another arm would take a via point (here step 1's left arm, which otherwise does)."""
    from dressbot.control.ik import IKConfig
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.tasks.jacket.arm_motion import plan_step_motion
    from dressbot.tasks.jacket.plan import ALONG_ARM_STEPS
    from dressbot.tasks.jacket.scene import START_Q

    assert ALONG_ARM_STEPS == (3, 4, 5)  # Table I: forearm, upper arm, shoulder
    robot, plan, step, uc, goals = _naive_step_1()
    links = ArmLinkDistance("baxter", first_link=2)
    dist = lambda a, b: links.distance({"left": a, "right": b})  # noqa: E731
    with_via = plan_step_motion(robot, plan, step, goals, dist, 0.12, IKConfig(), uc)
    straight = plan_step_motion(robot, plan, step, goals, dist, 0.12, IKConfig(), uc, along_arm=("left",))
    assert with_via.via and "left" in with_via.via[0]
    assert all("left" not in v for v in straight.via)
    np.testing.assert_allclose(straight.goals["left"], with_via.goals["left"])  # the same (skin-lifted) goal
    q0 = np.asarray(START_Q["left"])
    assert straight.user_gap_m <= uc.path_distance("left", q0, straight.goals["left"]) + 1e-12


def test_path_distance_is_the_smallest_gap_over_its_poses():
    """The vectorised clearance of a path (all poses' link samples in one distance test) is exactly the
    smallest per-pose gap of the min-jerk path's poses."""
    from dressbot.control.trajectory import minimum_jerk
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.tasks.jacket.arm_motion import UserClearance

    body, q = _user(0)
    uc = UserClearance(ArmLinkDistance("baxter"), body, q)
    rng = np.random.default_rng(3)
    for arm in ("left", "right"):
        for _ in range(5):
            q0, q1 = rng.uniform(-1.5, 1.5, 7), rng.uniform(-1.5, 1.5, 7)
            per_pose = [uc.arm_distance(arm, q0 + minimum_jerk(s) * (q1 - q0)) for s in np.linspace(0.0, 1.0, 11)]
            assert uc.path_distance(arm, q0, q1) == min(per_pose)


# ---------------------------------------------------------------- an arm without a goal holds (fourth session)
class _Arm:
    def __init__(self, q):
        self._q = np.asarray(q, dtype=float)
        self.limits = type("L", (), {"lower_rad": np.array([-1.5708, -1.0]), "upper_rad": np.array([2.094, 1.0])})()

    def q(self):
        return self._q.copy()


class _Robot:
    def __init__(self, left, right):
        self._arms = {"left": _Arm(left), "right": _Arm(right)}

    def arm(self, name):
        return self._arms[name]


def test_an_arm_without_a_goal_holds_inside_its_limits():
    """MuJoCo's soft limits let an arm rest just beyond one (right_w1 at -1.57087 against -1.5708 after a
    trial's step 5); step 6 has no right goal, and commanding the read joints back was refused by
    move_joints (InputError). The hold target is the read joints clipped into the limits."""
    from dressbot.tasks.jacket.arm_motion import StepGoals, hold_pose, plan_step_motion
    from dressbot.tasks.jacket.plan import PlanStep

    robot = _Robot([0.0, 0.5], [-1.57087, 0.2])
    np.testing.assert_array_equal(hold_pose(robot, "right"), [-1.5708, 0.2])
    np.testing.assert_array_equal(hold_pose(robot, "left"), [0.0, 0.5])  # inside: unchanged
    goals = StepGoals({"left": np.array([0.3, 0.4])}, ())
    motion = plan_step_motion(robot, None, PlanStep(6, np.zeros(3), None), goals, lambda ql, qr: 1.0, 0.12, None)
    lim = robot.arm("right").limits
    assert np.all(motion.goals["right"] >= lim.lower_rad) and np.all(motion.goals["right"] <= lim.upper_rad)
    np.testing.assert_allclose(motion.goals["right"], [-1.5708, 0.2], atol=0)
    np.testing.assert_array_equal(motion.goals["left"], [0.3, 0.4])

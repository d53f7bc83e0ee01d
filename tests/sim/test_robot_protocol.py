"""Conformance suite of the robot protocol, run against every backend (``robot_backends.FACTORIES``)."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.ik import solve_ik_for_robot
from dressbot.control.safety import SafetyConfig
from dressbot.core.errors import InputError, SafetyStop
from dressbot.sim import Arm, GraspStatus, Robot

from .robot_backends import FACTORIES, TOLERANCES, AnchorGarment

#: the MuJoCo position servos stop a joint moving at speed v within v * STOPPING_TIME_S [s] of travel (their
#: lag at a constant velocity command is ~0.06 s; measured ~0.033 s of travel after a halt at 0.3 rad/s)
STOPPING_TIME_S = 0.06

CASES = [(backend, robot) for backend in FACTORIES for robot in ("baxter", "wam")]
IDS = [f"{b}-{r}" for b, r in CASES]


@pytest.fixture(params=CASES, ids=IDS)
def make(request):
    backend, robot = request.param
    made = []

    def _make(seed: int = 0, safety: SafetyConfig | None = None):
        r = FACTORIES[backend](robot, seed, safety or SafetyConfig())
        made.append(r)
        return r

    _make.backend = backend  # type: ignore[attr-defined]
    yield _make
    for r in made:
        r.close()


#: bent configurations away from singularities (smallest singular value of J above the wrench
#: estimator's damping threshold, 0.15): the WAM's home is the straight-up singular pose
BENT_RAD = {"baxter": np.array([0.17, -0.23, 0.15, 1.88, 0.15, 0.81, 0.0]),
            "wam": np.array([0.0, 0.6, 0.0, 1.6, 0.0, 0.8, 0.0])}


def _first_arm(robot, bend: bool = True):
    """The robot's first arm, teleported (simulator set-up) to its bent configuration."""
    arm = robot.arm(next(iter(robot.arms)))
    if bend:
        robot.sim.teleport(arm.name, BENT_RAD[robot.name])
    return arm


def test_implements_the_protocol(make):
    robot = make()
    assert isinstance(robot, Robot)
    for arm in robot.arms.values():
        assert isinstance(arm, Arm)
        n = len(arm.joint_names)
        assert arm.q().shape == (n,) and arm.qd().shape == (n,)
        assert arm.jacobian().shape == (6, n)
        assert arm.estimated_wrench().shape == (6,)
        lim = arm.limits
        assert np.all(lim.lower_rad < lim.upper_rad) and np.all(lim.velocity_rad_s > 0)
        pose = arm.tip_pose()
        assert pose.p.shape == (3,)
        np.testing.assert_allclose(pose.R @ pose.R.T, np.eye(3), atol=1e-9)
    with pytest.raises(InputError, match="no arm"):
        robot.arm("tail")


def test_clock_is_monotone_one_period_per_step(make):
    robot = make()
    t = [robot.now()]
    for _ in range(25):
        robot.step()
        t.append(robot.now())
    tol = TOLERANCES[make.backend]
    dt = np.diff(t)
    assert np.all(dt > 0)
    if tol.clock_tick_s == 0:
        np.testing.assert_allclose(dt, robot.control_period_s, rtol=1e-9)
        assert robot.arm(next(iter(robot.arms))).joint_state().stamp_s == pytest.approx(t[-1])
    else:
        # real time: a step ends at the first clock tick at or after its own tick, ticks one period apart;
        # a step late by less than a period is caught up by the next one, a later one skips ticks. So most
        # steps take one period, and 24 steps after the first (which only reaches the next tick of the
        # joint-state grid) span at least 23 periods.
        assert abs(float(np.median(dt)) - robot.control_period_s) <= tol.clock_tick_s + 1e-9
        assert t[-1] - t[1] >= 23 * robot.control_period_s - 1e-9
        age = t[-1] - robot.arm(next(iter(robot.arms))).joint_state().stamp_s
        assert -tol.clock_tick_s - 1e-9 <= age <= tol.stamp_s


def test_velocity_command_integrates(make):
    robot = make()
    arm = _first_arm(robot)
    q0 = arm.q()
    qd = np.zeros(len(q0))
    qd[0] = 0.2 if q0[0] < 0.5 * (arm.limits.lower_rad[0] + arm.limits.upper_rad[0]) else -0.2
    steps = 50
    t_start = robot.now()
    for _ in range(steps):
        arm.command_joint_velocities(qd)
        robot.step()
    t_stop = robot.now()
    for _ in range(15):  # a zero command keeps the integrated target; the MuJoCo servos catch up with it
        arm.command_joint_velocities(np.zeros(len(q0)))
        robot.step()
    moved = arm.q() - q0
    # 0.1 rad on joint 0: steps * period in process; over ROS the time the command was held on the robot's clock
    expected = qd * (t_stop - t_start)
    # the servos settle to a few milliradians of their target (the kinematic arm is exact); over ROS the
    # first and the last command may reach the robot with delays differing by arrival_s (at 0.2 rad/s)
    np.testing.assert_allclose(moved, expected, atol=0.005 + 0.2 * TOLERANCES[make.backend].arrival_s)


def test_joint_limits_are_respected(make):
    robot = make()
    arm = _first_arm(robot)
    qd = np.zeros(len(arm.joint_names))
    qd[1] = arm.limits.velocity_rad_s[1]
    span = arm.limits.upper_rad[1] - arm.q()[1]
    for _ in range(int(span / (qd[1] * robot.control_period_s)) + 60):
        applied = arm.command_joint_velocities(qd)
        assert np.all(np.abs(applied) <= arm.limits.velocity_rad_s + 1e-12)
        robot.step()
    # servo overshoot past the clipped target stays within a few milliradians
    assert arm.q()[1] <= arm.limits.upper_rad[1] + 0.01


def test_halt_stops_within_one_control_period(make):
    robot = make()
    arm = _first_arm(robot)
    qd = np.zeros(len(arm.joint_names))
    qd[0] = 0.3 if arm.q()[0] < 0 else -0.3
    for _ in range(30):
        arm.command_joint_velocities(qd)
        robot.step()
    arm.halt()
    q_halt = arm.q()
    robot.step()
    # within one control period the arm is commanded to hold: on the kinematic backend it stands still at
    # once; the MuJoCo position servos brake it from 0.3 rad/s within their stopping distance
    travel = []
    for _ in range(30):
        travel.append(float(np.max(np.abs(arm.q() - q_halt))))
        robot.step()
    assert max(travel) <= STOPPING_TIME_S * 0.3
    assert float(np.max(np.abs(arm.qd()))) < 0.02


def test_command_times_out_and_the_arm_holds(make):
    robot = make()
    arm = _first_arm(robot)
    qd = np.zeros(len(arm.joint_names))
    qd[0] = 0.3 if arm.q()[0] < 0 else -0.3
    q0 = arm.q()
    arm.command_joint_velocities(qd)
    n_timeout = int(np.ceil(robot.command_timeout_s / robot.control_period_s))
    for _ in range(n_timeout + 3):
        robot.step()
    q_after = arm.q()
    # it moved while the command was fresh (0.3 rad/s for the timeout: 0.06-0.09 rad) ...
    assert abs(q_after[0] - q0[0]) >= 0.5 * 0.3 * robot.command_timeout_s
    for _ in range(20):
        robot.step()
    # ... and holds once the command timed out (within the servos' stopping distance)
    assert float(np.max(np.abs(arm.q() - q_after))) <= STOPPING_TIME_S * 0.3
    assert float(np.max(np.abs(arm.qd()))) < 0.02


def test_grasp_status(make):
    robot = make()
    arm = _first_arm(robot)
    assert arm.grasp_status() is GraspStatus.OPEN
    arm.close_gripper()
    robot.step()
    assert arm.grasp_status() is GraspStatus.CLOSED_EMPTY
    arm.open_gripper()
    robot.step()
    assert arm.grasp_status() is GraspStatus.OPEN
    robot.sim.add_garment(AnchorGarment(arm.tip_pose().p, np.zeros(3)))
    arm.close_gripper()
    robot.step()
    assert arm.grasp_status() is GraspStatus.HOLDING
    arm.open_gripper()
    robot.step()
    assert arm.grasp_status() is GraspStatus.OPEN


def test_wrench_is_the_force_on_the_end_effector_in_the_world_frame(make):
    robot = make()
    arm = _first_arm(robot)
    f_on_gripper = np.array([3.0, -2.0, -8.0])
    arm.close_gripper()

    def hold(n: int) -> np.ndarray:
        samples = []
        for _ in range(n):
            arm.command_joint_velocities(np.zeros(len(arm.joint_names)))
            robot.step()
            samples.append(arm.estimated_wrench()[:3])
        return np.mean(samples[20:], axis=0)

    # the sensed estimate of an arm at rest reads its gravity-model error: the force is the change from it,
    # as on a robot whose estimate is tared at rest
    offset = hold(80)
    garment = AnchorGarment(arm.tip_pose().p, f_on_gripper)
    robot.sim.add_garment(garment)
    loaded = hold(80)
    assert garment.calls >= 80
    np.testing.assert_allclose(robot.sim.true_external_force(arm.name), f_on_gripper)
    # default joint-torque noise 0.1 N m gives ~0.3-1 N per sample; a difference of two means of 60 samples
    # is within 0.7 N (sqrt(2) x the single mean's 0.5 N)
    np.testing.assert_allclose(loaded - offset, f_on_gripper, atol=0.7)


def test_force_limit_and_requested_stop_latch(make):
    robot = make(safety=SafetyConfig(force_limit_n=15.0))
    arm = _first_arm(robot)
    zero = np.zeros(len(arm.joint_names))
    robot.sim.add_garment(AnchorGarment(arm.tip_pose().p, np.array([0.0, 0.0, -25.0])))
    arm.close_gripper()
    with pytest.raises(SafetyStop) as info:
        for _ in range(20):
            arm.command_joint_velocities(zero)
            robot.step()
    assert info.value.reason == "force_limit"
    with pytest.raises(SafetyStop):  # latched
        arm.command_joint_velocities(zero)

    other = make(seed=1)
    a = _first_arm(other)
    other.request_stop("user_abort", "abort button")
    with pytest.raises(SafetyStop) as info:
        a.command_joint_velocities(np.zeros(len(a.joint_names)))
    assert info.value.reason == "user_abort"


def test_non_finite_command_is_refused(make):
    robot = make()
    arm = _first_arm(robot)
    bad = np.zeros(len(arm.joint_names))
    bad[2] = np.nan
    with pytest.raises(SafetyStop) as info:
        arm.command_joint_velocities(bad)
    assert info.value.reason == "invalid_command"
    with pytest.raises(InputError):
        make(seed=2).arm(arm.name).command_joint_velocities(np.zeros(3))


def test_move_joints_reaches_respects_speed_and_can_be_interrupted(make):
    robot = make()
    arm = _first_arm(robot)
    lim = arm.limits
    target = arm.q() + 0.25 * np.where(arm.q() < 0.5 * (lim.lower_rad + lim.upper_rad), 1.0, -1.0)
    speeds = []
    res = robot.move_joints({arm.name: target}, should_stop=lambda: speeds.append(np.abs(arm.qd())) and False)
    assert res.reached and not res.interrupted
    assert res.max_error_rad < 0.01
    # the planned speed is half the limits; tracking corrections stay well inside the limits
    assert float(np.max(np.array(speeds) / lim.velocity_rad_s)) < 0.9
    calls = iter(range(1000))
    res = robot.move_joints({arm.name: target - 0.2}, should_stop=lambda: next(calls) >= 5)
    assert res.interrupted and not res.reached
    q_stop = arm.q()
    for _ in range(10):
        robot.step()
    assert float(np.max(np.abs(arm.q() - q_stop))) < 0.01
    with pytest.raises(InputError, match="joint limits"):
        robot.move_joints({arm.name: lim.upper_rad + 0.1})


def test_ik_works_through_the_protocol(make):
    robot = make()
    arm = _first_arm(robot)
    p_goal = arm.tip_pose().p + np.array([0.05, 0.03, -0.04])
    res = solve_ik_for_robot(robot, arm.name, p_goal)
    assert res.converged
    robot.move_joints({arm.name: res.q_rad})
    assert float(np.linalg.norm(arm.tip_pose().p - p_goal)) < 0.005


def test_deterministic_by_seed(make):
    def run(seed: int):
        robot = make(seed=seed)
        arm = _first_arm(robot)
        robot.sim.add_garment(AnchorGarment(arm.tip_pose().p, np.array([0.0, 1.0, -4.0])))
        arm.close_gripper()
        qs, ws = [], []
        for k in range(40):
            qd = np.zeros(len(arm.joint_names))
            qd[k % len(qd)] = 0.1
            arm.command_joint_velocities(qd)
            robot.step()
            qs.append(arm.q())
            ws.append(arm.estimated_wrench())
        return np.array(qs), np.array(ws)

    q1, w1 = run(7)
    q2, w2 = run(7)
    tol = TOLERANCES[make.backend]
    if tol.replay_rad > 0:
        # over ROS the instant each command reaches the robot varies with the scheduling: the same commands
        # replay to within the timing tolerance (the noise samples then fall at different instants)
        np.testing.assert_allclose(q1, q2, atol=tol.replay_rad)
        return
    _, w3 = run(8)
    assert np.array_equal(q1, q2) and np.array_equal(w1, w2)
    assert not np.array_equal(w1, w3)  # the noise streams follow the seed


@pytest.mark.parametrize("name", ["baxter", "wam"])
def test_jacobian_matches_finite_differences_of_the_tip(name):
    """On the kinematic backend (exact integration); the MuJoCo backend's mj_jacSite Jacobian equals it
    (test_backends_agree_on_kinematics)."""
    robot = FACTORIES["kinematic"](name, 0, SafetyConfig())
    arm = _first_arm(robot)
    J = arm.jacobian().copy()
    p0 = arm.tip_pose().p
    qd = np.linspace(-0.05, 0.05, len(arm.joint_names))
    arm.command_joint_velocities(qd)
    robot.step()
    dp = arm.tip_pose().p - p0
    # first-order: error ~ |J'| |dq|^2 with |dq| ~ 5e-4 rad
    np.testing.assert_allclose(dp, J[:3] @ qd * robot.control_period_s, atol=1e-6)


@pytest.mark.parametrize("robot", ["baxter", "wam"])
def test_backends_agree_on_kinematics(robot):
    a = FACTORIES["mujoco"](robot, 0, SafetyConfig())
    b = FACTORIES["kinematic"](robot, 0, SafetyConfig())
    try:
        for name in a.arms:
            np.testing.assert_allclose(a.arm(name).q(), b.arm(name).q())
            np.testing.assert_allclose(a.arm(name).tip_pose().p, b.arm(name).tip_pose().p, atol=1e-9)
            np.testing.assert_allclose(a.arm(name).jacobian(), b.arm(name).jacobian(), atol=1e-9)
    finally:
        a.close()
        b.close()

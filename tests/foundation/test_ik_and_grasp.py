"""mink IK reaches FK-generated targets; unreachable targets are reported; grasp welds a free body."""

import numpy as np
import pytest

from dressbot.control import ResolvedRateController
from dressbot.control.ik import IKConfig, solve_ik
from dressbot.core.errors import InputError, UnreachableError
from dressbot.core.transforms import matrix_from_quat, rotation_error
from dressbot.robots import get_robot
from dressbot.robots.kinematics import hand_pose
from dressbot.sim import SceneBuilder


@pytest.mark.parametrize("robot,arm", [("wam", None), ("baxter", "right")])
def test_ik_reaches_reachable_poses(robot, arm):
    rng = np.random.default_rng(11)
    a = get_robot(robot).arm(arm)
    for _ in range(5):
        q = np.array([rng.uniform(0.8 * j.lower_rad, 0.8 * j.upper_rad) for j in a.joints])
        pose = hand_pose(robot, q, arm=arm, site=a.tip_site)
        R = matrix_from_quat(pose["quaternion_wxyz"])
        r = solve_ik(robot, a.name, pose["position"], R)
        assert r.converged
        got = hand_pose(robot, r.q_rad, arm=arm, site=a.tip_site)
        assert np.linalg.norm(np.subtract(got["position"], pose["position"])) < 1.5e-3
        assert np.linalg.norm(rotation_error(R, matrix_from_quat(got["quaternion_wxyz"]))) < 2e-2


def test_unreachable_target_raises_clear_error():
    with pytest.raises(UnreachableError, match="cannot reach"):
        solve_ik("wam", "arm", [3.0, 0.0, 0.0], config=IKConfig(restarts=1),
                 raise_on_failure=True)


def test_ik_is_deterministic():
    a = solve_ik("baxter", "left", [0.7, 0.4, 0.1])
    b = solve_ik("baxter", "left", [0.7, 0.4, 0.1])
    assert np.array_equal(a.q_rad, b.q_rad)


def _shoe_world():
    b = SceneBuilder().add_robot("wam", pos=(0, 0, 0.5))
    b.add_body_xml('<body name="shoe" pos="0.5 0 0.3"><freejoint/><geom type="box" size="0.1 0.04 0.03" mass="0.3"/>'
                   '</body><body name="table" pos="0.5 0 0.13"><geom type="box" size="0.3 0.3 0.14"/></body>')
    b.add_graspable("shoe")
    return b.build()


def test_grasp_welds_and_release_drops_a_free_body():
    w = _shoe_world()
    arm = w.arm("arm")
    R_down = np.diag([1.0, -1.0, -1.0])
    base = w.body_pose("wam_base")
    r = solve_ik("wam", "arm", w.body_pose("shoe").p + [0, 0, 0.045] - base.p, R_down)
    assert r.converged
    arm.set_q(r.q_rad)
    w.step(50)
    arm.grasp("shoe")
    p0 = arm.tip_pose().p
    ctl = ResolvedRateController(gain_per_s=3.0)
    for _ in range(200):
        arm.command_joint_velocities(ctl.command(arm, p0 + [0, 0, 0.2], R_down))
        w.step(5)
    assert w.body_pose("shoe").p[2] > 0.45  # lifted with the gripper
    arm.release()
    w.step(400)
    assert w.body_pose("shoe").p[2] < 0.32  # back on the table


def test_grasp_out_of_reach_is_refused():
    w = _shoe_world()
    with pytest.raises(InputError, match="from the arm gripper"):
        w.arm("arm").grasp("shoe")


# -- damped least-squares IK (IKConfig(solver="dls")) ------------------------------------------------

DLS = IKConfig(solver="dls", restarts=6)


@pytest.mark.parametrize("robot,arm", [("wam", None), ("baxter", "right")])
def test_dls_ik_reaches_reachable_poses_from_a_nearby_start(robot, arm):
    from dressbot.control.ik import solve_ik_dls

    rng = np.random.default_rng(12)
    a = get_robot(robot).arm(arm)
    lo = np.array([j.lower_rad for j in a.joints])
    hi = np.array([j.upper_rad for j in a.joints])
    for _ in range(5):
        q = rng.uniform(0.8 * lo, 0.8 * hi)
        pose = hand_pose(robot, q, arm=arm, site=a.tip_site)
        R = matrix_from_quat(pose["quaternion_wxyz"])
        q0 = np.clip(q + rng.normal(0.0, 0.3, size=q.shape), lo, hi)
        r = solve_ik_dls(robot, a.name, pose["position"], R, q_init=q0, config=DLS)
        assert r.converged
        assert np.all(r.q_rad >= lo) and np.all(r.q_rad <= hi)
        got = hand_pose(robot, r.q_rad, arm=arm, site=a.tip_site)
        assert np.linalg.norm(np.subtract(got["position"], pose["position"])) <= DLS.position_tolerance_m + 1e-12
        assert np.linalg.norm(rotation_error(R, matrix_from_quat(got["quaternion_wxyz"]))) \
            <= DLS.rotation_tolerance_rad + 1e-9
        # the same through the mink entry point's dispatch
        r2 = solve_ik(robot, a.name, pose["position"], R, q_init={a.name: q0}, config=DLS)
        assert np.array_equal(r.q_rad, r2.q_rad)


def test_dls_ik_position_only_and_determinism():
    from dressbot.control.ik import solve_ik_dls

    a = solve_ik_dls("wam", "arm", [0.5, 0.1, 0.2], config=DLS)
    b = solve_ik_dls("wam", "arm", [0.5, 0.1, 0.2], config=DLS)
    assert a.converged and a.rotation_error_rad == 0.0 and np.array_equal(a.q_rad, b.q_rad)
    got = hand_pose("wam", a.q_rad, site=get_robot("wam").arm(None).tip_site)
    assert np.linalg.norm(np.subtract(got["position"], [0.5, 0.1, 0.2])) <= DLS.position_tolerance_m + 1e-12


def test_dls_ik_does_not_stall_against_a_joint_limit():
    """Shoulder pitch at its lower limit, a target 5.8 cm away: a step clipped at the limit stalls ~6 mm
    short (checked when this case was chosen); leaving the pinned joint out of the step converges."""
    from dressbot.control.ik import solve_ik_dls

    a = get_robot("wam").arm(None)
    q0 = np.array([-0.405, a.joints[1].lower_rad, -1.902, -0.238, 0.091, -0.369, 0.244])
    r = solve_ik_dls("wam", "arm", [-0.7566, 0.5237, -0.4428], q_init=q0, config=IKConfig(solver="dls", restarts=0))
    assert r.converged and r.q_rad[1] >= a.joints[1].lower_rad


def test_dls_ik_unreachable_and_bad_solver():
    from dressbot.control.ik import solve_ik_dls

    with pytest.raises(UnreachableError, match="cannot reach"):
        solve_ik_dls("wam", "arm", [3.0, 0.0, 0.0], config=IKConfig(solver="dls", restarts=1), raise_on_failure=True)
    r = solve_ik_dls("wam", "arm", [3.0, 0.0, 0.0], config=IKConfig(solver="dls", restarts=1))
    assert not r.converged and r.position_error_m > 1.0
    with pytest.raises(InputError, match="solver"):
        solve_ik("wam", "arm", [0.5, 0.0, 0.2], config=IKConfig(solver="newton"))


@pytest.mark.parametrize("backend", ["mujoco", "kinematic"])
def test_dls_ik_for_robot_uses_the_base_pose(backend):
    """World-frame targets on a moved, rotated base (the robot protocol's base_pose), on both backends."""
    from dressbot.control.ik import solve_ik_for_robot
    from dressbot.core.transforms import rot_z
    from dressbot.sim import KinematicRobot, MujocoRobot

    base_p, yaw = np.array([0.3, -0.2, 0.6]), 0.7
    if backend == "mujoco":
        robot = MujocoRobot(SceneBuilder().add_robot("wam", pos=base_p, yaw_rad=yaw).build())
    else:
        robot = KinematicRobot("wam", base_pos=base_p, base_yaw_rad=yaw)
    R_down = np.diag([1.0, -1.0, -1.0])
    p_world = base_p + rot_z(yaw) @ np.array([0.5, 0.1, 0.0])
    r = solve_ik_for_robot(robot, "arm", p_world, R_down, config=DLS)
    assert r.converged
    if robot.sim is not None:
        robot.sim.teleport("arm", r.q_rad)
    tip = robot.arm("arm").tip_pose()
    assert np.linalg.norm(tip.p - p_world) <= DLS.position_tolerance_m + 1e-6
    assert np.linalg.norm(rotation_error(R_down, tip.R)) <= DLS.rotation_tolerance_rad + 1e-6


@pytest.mark.parametrize("solver", ["dls", "mink"])
def test_ik_keeps_the_limit_margin(solver):
    """A target reached with the base joint at its upper limit: with a margin, the solution stays that far
    inside (where the safety monitor lets a joint move reach it) and the other joints make up for it."""
    a = get_robot("wam").arm(None)
    hi = a.joints[0].upper_rad
    q = np.array([hi, 0.6, 0.3, 1.5, 0.2, 0.4, 0.0])
    p = hand_pose("wam", q, site=a.tip_site)["position"]
    free = solve_ik("wam", "arm", p, q_init={"arm": q}, config=IKConfig(solver=solver, restarts=0))
    kept = solve_ik("wam", "arm", p, q_init={"arm": q},
                    config=IKConfig(solver=solver, restarts=0, limit_margin_rad=0.05))
    assert free.converged and kept.converged
    assert free.q_rad[0] > hi - 0.05  # without the margin the base joint stays at (or near) its limit
    lo_all = np.array([j.lower_rad for j in a.joints]) + 0.05 - 1e-6
    hi_all = np.array([j.upper_rad for j in a.joints]) - 0.05 + 1e-6
    assert np.all(kept.q_rad >= lo_all) and np.all(kept.q_rad <= hi_all)

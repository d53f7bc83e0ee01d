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

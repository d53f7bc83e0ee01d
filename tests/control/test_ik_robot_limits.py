"""IK through the robot protocol when a joint reads a hair outside its limit (a servo resting on it)."""

import numpy as np

from dressbot.control.ik import solve_ik_for_robot
from dressbot.sim import KinematicRobot


def test_ik_converges_from_joints_read_just_past_a_limit():
    robot = KinematicRobot("baxter", base_pos=(0.0, 0.0, 0.93))
    q_goal = np.array([0.2, -0.3, 0.1, 1.2, 0.0, 0.8, 0.0])
    robot.sim.teleport("left", q_goal)
    target = robot.arm("left").tip_pose()
    for name in ("left", "right"):  # as after a move onto a limit: w1 reads 1e-5 rad below its lower limit
        arm = robot.arm(name)
        q = arm.q()
        q[5] = arm.limits.lower_rad[5] - 1e-5
        robot.sim.teleport(name, q)
    res = solve_ik_for_robot(robot, "left", target.p, target.R)
    assert res.converged and res.position_error_m <= 1e-3
    assert np.all(res.q_rad >= robot.arm("left").limits.lower_rad - 1e-9)

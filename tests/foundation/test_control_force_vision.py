"""Seed 000 eq. (4), the hybrid force/vision controller, as the glove's base-to-tip runs it: through eq. (3)
on a robot-protocol arm, the visual error decays at K1 (vision only) and the force term balances it."""

from __future__ import annotations

import numpy as np

from dressbot.control import HybridForceVision
from dressbot.sim import KinematicRobot


def _rotz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_vision_only_error_decays_at_k1_in_a_rotated_local_frame():
    robot = KinematicRobot("baxter", base_pos=(0.0, 0.0, 0.93), control_period_s=0.01)
    arm = robot.arm("left")
    pose0 = arm.tip_pose()
    K1 = 2.0
    ctl = HybridForceVision(gain_vision_per_s=K1, gain_force_m_per_n_s=0.0, max_speed_m_s=1.0)
    R_local = _rotz(0.7)  # the local (hand) frame is not the world frame
    goal = pose0.p + np.array([0.03, -0.02, 0.02])
    e0 = float(np.linalg.norm(goal - pose0.p))
    T = 0.5
    for _ in range(int(round(T / robot.control_period_s))):
        pose = arm.tip_pose()  # the visual feature: here the grasp point itself
        arm.command_joint_velocities(ctl.command(arm.jacobian(), pose.R, R_local, pose.p, goal, np.zeros(3),
                                                 np.zeros(3), pose0.R))
        robot.step()
    e = float(np.linalg.norm(goal - arm.tip_pose().p))
    assert abs(e - e0 * np.exp(-K1 * T)) < 0.2 * e0 * np.exp(-K1 * T) + 1e-4


def test_the_force_term_balances_the_visual_term_at_k1_e_over_k2():
    """Steady state of eq. (4): K1 (P_d - P) + K2 (F_d - F) = 0, so a feature error e is held by a force
    error K1 e / K2 (the balance that stopped the MuJoCo trials before the PBVS fix)."""
    ctl = HybridForceVision(gain_vision_per_s=1.2, gain_force_m_per_n_s=0.006, max_speed_m_s=1.0)
    e = 0.05
    f_d = np.array([0.0, 0.0, 4.0])
    f = f_d + np.array([0.0, 0.0, 1.2 * e / 0.006])  # 10 N above the set point
    v = ctl.local_velocity(np.zeros(3), np.array([0.0, 0.0, e]), f, f_d)
    assert np.allclose(v, 0.0, atol=1e-12)
    # a larger force than that backs the end effector off along the force axis
    assert ctl.local_velocity(np.zeros(3), np.array([0.0, 0.0, e]), f + [0, 0, 1.0], f_d)[2] < 0.0

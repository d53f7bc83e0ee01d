"""A joint commanded past its limit stops at the safety monitor's soft limit, and its hard stop never loads.

The monitor stops motion ``SafetyConfig.position_margin_rad`` inside the joint range on the measured q; the
MuJoCo servo target must respect the same margin (``SimArm._apply``), or the target, which leads the
measured q by the servo lag, drives the joint onto its hard stop. MuJoCo's limit constraint torque would
then enter the sensed wrench as an external force (issue 12: Baxter's right e1 at -0.052 rad, a 23 N
phantom at the grasp and a safety stop in Table I).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimator, WrenchEstimatorConfig
from dressbot.sim import MujocoRobot, SceneBuilder

E1 = 3  # Baxter's elbow e1: lower limit -0.05 rad (straight arm), the joint of the Table I stops
NOISELESS = WrenchEstimatorConfig(torque_noise_nm=0.0, friction_nm=0.0, gravity_error_fraction=0.0)


def _limit_torque_nm(robot: MujocoRobot, joint: str) -> float:
    """MuJoCo's joint-limit constraint force on ``joint`` now [N m] (0 when its stop is not touched)."""
    m, d = robot.world.model, robot.world.data
    jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)
    return sum(abs(float(d.efc_force[k])) for k in range(d.nefc)
               if d.efc_type[k] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT and d.efc_id[k] == jid)


@pytest.mark.parametrize("load_n", [0.0, 5.0])
def test_command_past_the_limit_ends_at_the_soft_limit_without_a_phantom_wrench(load_n):
    b = SceneBuilder(floor=False)
    b.add_robot("baxter")
    b.safety = SafetyConfig(force_limit_n=15.0)  # seed 000's stop
    b.wrench = NOISELESS
    robot = MujocoRobot(b.build(seed=0))
    arm, sim = robot.arm("right"), robot.world.arm("right")
    margin = b.safety.position_margin_rad
    soft_lower = sim.lower_rad[E1] + margin
    qd = np.zeros(7)
    qd[E1] = -0.5  # from 0.75 rad: at the soft limit after ~1.6 s, then 1 s more of commands past it
    load = np.zeros(3)
    for k in range(260):
        if k == 150:  # a steady 5 N at the grasp that also extends the elbow (eq. (4)'s pull on the cuff)
            Jc = sim.jacobian()[:3, E1]
            load = -load_n * Jc / np.linalg.norm(Jc)
            sim.set_external_force(load)
        arm.command_joint_velocities(qd)  # raises SafetyStop on a phantom force over 15 N
        robot.step()
    q = arm.q()[E1]
    assert sim._q_target[E1] == pytest.approx(soft_lower)
    if load_n == 0.0:
        # unloaded, the servo settles on its target: the joint ends at the soft limit
        assert q == pytest.approx(soft_lower, abs=5e-4)
    else:
        # the load bends the servo (kp 600 N m/rad) past its target by tau / kp ~ 5 mrad: still inside the
        # hard range, so the stop carries nothing
        assert sim.lower_rad[E1] + 0.002 < q < soft_lower
    assert _limit_torque_nm(robot, "right_e1") == 0.0
    # the estimate reads the garment force and nothing else (without the margin: a 27 N stop with the 5 N
    # load): what the same estimator makes of the load's own joint torques J^T F. (Near the straight arm's
    # singularity its damped least squares shrinks and turns a 5 N force by ~1.8 N; that is the estimator,
    # not the limit.)
    J = sim.jacobian()
    cfg = NOISELESS.for_robot(robot.description)
    expected = WrenchEstimator(cfg, np.random.default_rng(0)).update(J, J[:3].T @ load,
                                                                     n_samples=cfg.median_window)
    np.testing.assert_allclose(arm.estimated_wrench()[:3], expected[:3], atol=0.1)

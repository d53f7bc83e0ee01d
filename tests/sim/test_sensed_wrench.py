"""The sensed wrench estimate (joint torques minus the robot's model) against MuJoCo's contact forces.

Baxter's left gripper presses into a wall (a box), the seed 000 hand (palm up) and the seed 001
mannequin (on top of the head); the estimate at the grasp point is compared with the sum of
``mj_contactForce`` over the arm's contacts, in the world frame.
"""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.core.errors import ConfigError

from .contact_scenes import BENT, TARGETS, contact_force_on_gripper, press, press_scene

EXACT = WrenchEstimatorConfig(torque_noise_nm=0.0, friction_nm=0.0, gravity_error_fraction=0.0)


def _pairs(name: str, wrench: WrenchEstimatorConfig, seed: int = 0, steps: int = 70):
    """(estimate, contact force, predicted model error) per control period while in contact below 130 N."""
    # no safety stop: the push goes past the ISO/TS 15066 limits (the safety tests check those)
    robot = press_scene(name, wrench, SafetyConfig(force_limit_n=None, body_region_limits=False), seed=seed)
    arm = robot.arm("left")
    sim_arm = robot.world.arm("left")
    d = robot.world.data
    wrench = wrench.for_robot(robot.description)  # the robot's own friction where the test left it open
    rows = []
    for _ in press(robot, steps, rate_m=0.002):
        est = arm.estimated_wrench()[:3]
        true = contact_force_on_gripper(robot)
        J = sim_arm.jacobian()
        tau_err = wrench.model_error_nm(J, d.qvel[sim_arm._dadr], d.qfrc_gravcomp[sim_arm._dadr])
        predicted = np.linalg.lstsq(J.T, tau_err, rcond=None)[0][:3]  # J^T F = tau: the force it reads
        if 5.0 < np.linalg.norm(true) < 130.0:
            rows.append((est, true, predicted))
    assert len(rows) >= 10, f"{name}: only {len(rows)} periods in contact"
    return tuple(np.array(c) for c in zip(*rows, strict=True))


@pytest.mark.parametrize("name", list(TARGETS))
def test_exact_model_reads_the_contact_force(name):
    est, true, _ = _pairs(name, EXACT)
    assert float(np.max(np.linalg.norm(true, axis=1))) > 60.0  # a real push
    # with the robot's model exact and no noise the difference of torques is J^T F_contact: the only
    # error is that the estimate is formed at the configuration after the step (sub-newton here)
    np.testing.assert_allclose(est, true, atol=0.2)


@pytest.mark.parametrize("name", list(TARGETS))
def test_a_stated_model_error_is_what_the_estimate_reads(name):
    # the default friction, and the 2 % gravity-model error studied as a sensitivity (docs/foundation.md)
    cfg = WrenchEstimatorConfig(gravity_error_fraction=0.02)
    est, true, predicted = _pairs(name, cfg, seed=3)
    err = est - true
    # the stated model error (2 % gravity model, 0.2 N m friction) explains the mean error: what is
    # left is the joint-torque noise, 0.1 N m -> ~0.3-1 N per sample and axis, averaged over >= 10 samples
    n = len(err)
    noise_n = 1.0
    np.testing.assert_allclose(np.mean(err - predicted, axis=0), 0.0, atol=4.0 * noise_n / np.sqrt(n))
    # and bounds every sample: |error| <= |predicted bias| + 4 sigma of the noise
    assert float(np.max(np.abs(err - predicted))) < 4.0 * noise_n
    assert float(np.max(np.linalg.norm(predicted, axis=1))) > 1.0  # the model error is not negligible


def test_friction_and_garment_force_on_the_kinematic_backend():
    from dressbot.sim import KinematicRobot

    robot = KinematicRobot("baxter", seed=0, wrench=WrenchEstimatorConfig(torque_noise_nm=0.0, friction_nm=0.2))
    robot.sim.teleport("left", BENT)  # well away from singularities: the pseudo-inverse is undamped
    arm = robot.arm("left")
    robot.step()
    np.testing.assert_allclose(arm.estimated_wrench()[:3], 0.0, atol=1e-12)  # no gravity model here
    arm.command_joint_velocities(np.array([0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0]))
    robot.step()
    robot.step()
    J = arm.jacobian()
    tau = np.zeros(7)
    tau[3] = -0.2 * np.tanh(arm.qd()[3] / 0.05)  # friction opposes the elbow's motion
    # maps back to the friction; the sample was formed one period earlier, 0.2 rad/s x 10 ms of elbow motion
    np.testing.assert_allclose(J.T @ arm.estimated_wrench(), tau, atol=5e-3)
    assert abs(tau[3]) > 0.19


def test_model_error_terms():
    c = WrenchEstimatorConfig(friction_nm=0.5, payload_error_kg=0.2, gravity_error_fraction=0.1)
    J = np.vstack([np.eye(3, 7), np.zeros((3, 7))])
    g = np.arange(7, dtype=float)
    tau = c.model_error_nm(J, np.array([1.0, -1.0, 0, 0, 0, 0, 0]), g)
    # friction opposes the motion (tanh(20) = 1 to double precision); the payload error weighs down;
    # the gravity model is 10 % off
    np.testing.assert_allclose(tau[:2], [-0.5 + 0.0, 0.5 + 0.1], rtol=1e-12)
    np.testing.assert_allclose(tau[2], -9.81 * 0.2 + 0.2, rtol=1e-12)
    np.testing.assert_allclose(tau[3:], 0.1 * g[3:], rtol=1e-12)
    np.testing.assert_allclose(c.model_error_nm(J, np.zeros(7))[3:], 0.0)  # no gravity torques given
    with pytest.raises(ConfigError, match="friction_nm"):
        WrenchEstimatorConfig(friction_nm=-1.0)
    with pytest.raises(ConfigError, match="median_window"):
        WrenchEstimatorConfig(median_window=0)


def test_unmodelled_friction_is_the_robots_own_unless_chosen():
    from dressbot.robots.description import get_robot

    open_cfg = WrenchEstimatorConfig()
    assert open_cfg.for_robot(get_robot("baxter")).friction_nm == 0.0  # series elastic: sensed after the gearbox
    assert open_cfg.for_robot(get_robot("wam")).friction_nm == 0.2  # cable drives inside the sensed torque
    assert WrenchEstimatorConfig(friction_nm=0.5).for_robot(get_robot("baxter")).friction_nm == 0.5
    with pytest.raises(ConfigError, match="for_robot"):
        open_cfg.model_error_nm(np.zeros((6, 7)), np.zeros(7))


def test_a_garment_force_is_checked_as_before() -> None:
    """The per-step check of a garment model's force (sim.world.garment_force): the array itself when it
    is a finite float64 (3,), otherwise check_array's conversion or its InputError."""
    import numpy as np
    import pytest

    from dressbot.core.errors import InputError
    from dressbot.sim.world import garment_force

    f = np.array([1.0, -2.0, 0.5])
    assert garment_force(f, "left") is f
    assert garment_force([1, 2, 3], "left").dtype == np.float64
    for bad in (np.array([1.0, np.nan, 0.0]), np.array([np.inf, 0.0, 0.0]), np.zeros(2), np.zeros((3, 1))):
        with pytest.raises(InputError, match="garment force on left"):
            garment_force(bad, "left")

"""The sensed wrench estimate (``WrenchEstimatorConfig(source="sensed")``) against MuJoCo's contact forces."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dressbot.control import ResolvedRateController
from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.core.errors import ConfigError
from dressbot.sim import MujocoRobot, SceneBuilder

BENT = np.array([0.17, -0.23, 0.15, 1.88, 0.15, 0.81, 0.0])


def _tip_at_bent() -> np.ndarray:
    b = SceneBuilder(floor=False)
    b.add_robot("baxter")
    r = MujocoRobot(b.build())
    r.sim.teleport("left", BENT)
    return r.arm("left").tip_pose().p


def _table_scene(wrench: WrenchEstimatorConfig, seed: int = 0) -> tuple[MujocoRobot, float]:
    """Baxter's left gripper 2 cm above a table (a box that collides with the robot's geoms)."""
    p0 = _tip_at_bent()
    top = float(p0[2] - 0.02)
    b = SceneBuilder(floor=False)
    b.add_robot("baxter")
    b.add_body_xml(f'<body name="table" pos="{p0[0]} {p0[1]} {top - 0.05}">'
                   f'<geom name="table" type="box" size="0.3 0.3 0.05" contype="1" conaffinity="2"/></body>')
    b.wrench = wrench
    b.safety = SafetyConfig(force_limit_n=None)
    robot = MujocoRobot(b.build(seed=seed))
    robot.sim.teleport("left", BENT)
    return robot, top


def _force_of_table_on_robot(robot: MujocoRobot) -> np.ndarray:
    m, d = robot.world.model, robot.world.data
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if table not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f_world = c.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2, world frame
        total += f_world if c.geom1 == table else -f_world
    return total


def _press(robot: MujocoRobot, steps: int):
    arm = robot.arm("left")
    ctl = ResolvedRateController(gain_per_s=2.0)
    p, R = arm.tip_pose()
    for k in range(steps):  # the target sinks 1 mm per period into the table
        arm.command_joint_velocities(ctl.command(arm, p + np.array([0.0, 0.0, -0.001 * k]), R))
        robot.step()
        yield k


def test_pressing_into_a_table_reads_the_contact_force():
    robot, _ = _table_scene(WrenchEstimatorConfig(source="sensed", torque_noise_nm=0.0))
    arm = robot.arm("left")
    pairs = []
    for k in _press(robot, 120):
        if k >= 40:
            pairs.append((arm.estimated_wrench()[:3], _force_of_table_on_robot(robot)))
    est, true = map(np.array, zip(*pairs, strict=True))
    assert float(np.max(true[:, 2])) > 30.0  # a real push, upwards on the gripper
    # the contacts are on the gripper, whose wrench at the grasp point J^T maps back exactly: the error is
    # the one-step lag between the contact solve and the sample (sub-newton at these force rates)
    np.testing.assert_allclose(est, true, atol=0.2)


def test_with_joint_torque_noise_the_mean_error_stays_within_the_noise():
    robot, _ = _table_scene(WrenchEstimatorConfig(source="sensed"), seed=3)
    arm = robot.arm("left")
    errors = []
    for k in _press(robot, 120):
        if k >= 60:
            errors.append(arm.estimated_wrench()[:3] - _force_of_table_on_robot(robot))
    errors = np.array(errors)
    # 0.1 N m joint-torque noise gives ~0.3-1 N per sample and axis; 60 samples average it to < 0.5 N
    np.testing.assert_allclose(np.mean(errors, axis=0), 0.0, atol=0.5)
    assert float(np.max(np.std(errors, axis=0))) < 3.0


def test_injected_source_does_not_see_contacts():
    robot, _ = _table_scene(WrenchEstimatorConfig(source="injected", torque_noise_nm=0.0))
    arm = robot.arm("left")
    for _ in _press(robot, 90):
        pass
    assert float(np.linalg.norm(_force_of_table_on_robot(robot))) > 20.0
    np.testing.assert_allclose(arm.estimated_wrench()[:3], 0.0, atol=1e-9)


def test_model_error_terms():
    c = WrenchEstimatorConfig(source="sensed", friction_nm=0.5, payload_error_kg=0.2)
    J = np.vstack([np.eye(3, 7), np.zeros((3, 7))])
    tau = c.model_error_nm(J, np.array([1.0, -1.0, 0, 0, 0, 0, 0]))
    # friction opposes the motion (tanh(20) = 1 to double precision); the payload error weighs down
    np.testing.assert_allclose(tau[:2], [-0.5, 0.5], rtol=1e-12)
    np.testing.assert_allclose(tau[2], -9.81 * 0.2, rtol=1e-12)
    with pytest.raises(ConfigError, match="source"):
        WrenchEstimatorConfig(source="truth")

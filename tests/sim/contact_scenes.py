"""Scenes in which Baxter's left gripper presses into a wall, the seed 000 hand or the seed 001 mannequin.

The gripper starts at a bent configuration, closed, with the target surface a little ahead of it along
its approach axis (the grasp frame's z); :func:`press` then sinks the position target 1-2 mm per control
period along that axis, so the push loads the shoulder and elbow rather than the 15 N m wrist joints.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import mujoco
import numpy as np

from dressbot.control import ResolvedRateController
from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.humans import Hand, Mannequin
from dressbot.sim import MujocoRobot, SceneBuilder

BENT = np.array([0.17, -0.23, 0.15, 1.88, 0.15, 0.81, 0.0])
#: the hand turned palm up (about +y by 90 deg), so the gripper presses on the palm's flat face
PALM_UP_QUAT = "0.70710678 0 0.70710678 0"
WALL_XML = '<geom name="wall" type="box" size="0.2 0.2 0.05" contype="1" conaffinity="1"/>'


class Target(NamedTuple):
    body_xml: str  # MJCF of the thing pressed on, placed at the origin
    geom: str  # the geom the gripper presses on
    quat: str  # orientation of the thing [w x y z]


TARGETS = {
    "wall": Target(WALL_XML, "wall", "1 0 0 0"),
    "hand": Target(Hand().mjcf(), "hand_palm", PALM_UP_QUAT),
    "mannequin": Target(Mannequin().mjcf(), "mq_head", "1 0 0 0"),
}


def _robot(extra_xml: str | None, wrench: WrenchEstimatorConfig, safety: SafetyConfig, seed: int) -> MujocoRobot:
    b = SceneBuilder(floor=False)
    b.add_robot("baxter")
    if extra_xml is not None:
        b.add_body_xml(extra_xml)
    b.wrench = wrench
    b.safety = safety
    robot = MujocoRobot(b.build(seed=seed))
    robot.sim.teleport("left", BENT)
    robot.arm("left").close_gripper()
    for _ in range(30):  # let the fingers close and the estimate settle
        robot.step()
    return robot


def _wrapped(target: Target, pos: np.ndarray) -> str:
    return (f'<body name="pressed" pos="{pos[0]:.9g} {pos[1]:.9g} {pos[2]:.9g}" quat="{target.quat}">'
            f"{target.body_xml}</body>")


def press_scene(name: str, wrench: WrenchEstimatorConfig | None = None, safety: SafetyConfig | None = None,
                seed: int = 0, clearance_m: float = 0.02) -> MujocoRobot:
    """Baxter with the target ``name`` (a key of :data:`TARGETS`) ``clearance_m`` ahead of the gripper."""
    wrench = wrench or WrenchEstimatorConfig()
    safety = safety or SafetyConfig(force_limit_n=None)
    target = TARGETS[name]
    probe = _robot(_wrapped(target, np.zeros(3)), wrench, safety, seed)
    m, d = probe.world.model, probe.world.data
    pose = probe.arm("left").tip_pose()
    axis = pose.R[:, 2]
    gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, target.geom)
    centre = d.geom_xpos[gid].copy()
    # the point of the geom's surface that faces the gripper: a ray along the approach axis
    dist = mujoco.mju_rayGeom(d.geom_xpos[gid], d.geom_xmat[gid], m.geom_size[gid], centre - 0.5 * axis, axis,
                              int(m.geom_type[gid]))
    assert dist > 0
    surface = centre + (dist - 0.5) * axis
    return _robot(_wrapped(target, pose.p + clearance_m * axis - surface), wrench, safety, seed)


def press(robot: MujocoRobot, steps: int, rate_m: float = 0.001) -> Iterator[int]:
    """Sink the left gripper's position target ``rate_m`` per control period along its approach axis."""
    arm = robot.arm("left")
    ctl = ResolvedRateController(gain_per_s=2.0)
    p, R = arm.tip_pose()
    for k in range(steps):
        arm.command_joint_velocities(ctl.command(arm, p + R[:, 2] * (rate_m * k), R))
        robot.step()
        yield k


def contact_force_on_gripper(robot: MujocoRobot, arm_name: str = "left") -> np.ndarray:
    """Sum of MuJoCo's contact forces (3,) [N] on the arm's links and gripper, world frame."""
    m, d = robot.world.model, robot.world.data
    mine = set(robot.world.arm(arm_name)._bodies.tolist())
    total = np.zeros(3)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        on1, on2 = int(m.geom_bodyid[c.geom1]) in mine, int(m.geom_bodyid[c.geom2]) in mine
        if on1 == on2:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        f_world = c.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2, world frame
        total += -f_world if on1 else f_world
    return total

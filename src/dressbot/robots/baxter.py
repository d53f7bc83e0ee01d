"""Rethink Baxter: torso with two 7-DOF arms and electric parallel grippers.

Joint origins, axes and limits follow the published Baxter description (frame ``base``; ``torso``
coincides with ``base``). Every joint axis is the local z axis; angles are radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dressbot.core.collision import ROBOT_CONAFFINITY, ROBOT_CONTYPE
from dressbot.robots.description import ArmDescription, JointSpec, RobotDescription
from dressbot.robots.mjcf import capsule_between, fmt, quat_attr_from_rpy

HALF_PI = math.pi / 2

#: arm mount pose in ``base``: xyz [m], rpy [rad]
ARM_MOUNTS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "left": ((0.024645, 0.219645, 0.118588), (0.0, 0.0, 0.7854)),
    "right": ((0.024645, -0.219645, 0.118588), (0.0, 0.0, -0.7854)),
}


@dataclass(frozen=True)
class BaxterJoint:
    """Joint origin in its parent link (xyz [m], rpy [rad]), limits [rad], velocity [rad/s], effort [N m]."""

    name: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    lower: float
    upper: float
    velocity: float
    effort: float
    mass_kg: float  # link mass (published description, rounded)
    radius_m: float  # collision capsule radius


JOINTS: tuple[BaxterJoint, ...] = (
    BaxterJoint("s0", (0.055695, 0.0, 0.011038), (0.0, 0.0, 0.0), -1.70168, 1.70168, 1.5, 50.0, 5.70, 0.075),
    BaxterJoint("s1", (0.069, 0.0, 0.27035), (-HALF_PI, 0.0, 0.0), -2.147, 1.047, 1.5, 100.0, 3.23, 0.07),
    BaxterJoint("e0", (0.102, 0.0, 0.0), (HALF_PI, 0.0, HALF_PI), -3.05418, 3.05418, 1.5, 50.0, 4.31, 0.06),
    BaxterJoint("e1", (0.069, 0.0, 0.26242), (-HALF_PI, -HALF_PI, 0.0), -0.05, 2.618, 1.5, 50.0, 2.07, 0.06),
    BaxterJoint("w0", (0.10359, 0.0, 0.0), (HALF_PI, 0.0, HALF_PI), -3.059, 3.059, 4.0, 15.0, 2.25, 0.05),
    BaxterJoint("w1", (0.01, 0.0, 0.2707), (-HALF_PI, -HALF_PI, 0.0), -1.5708, 2.094, 4.0, 15.0, 1.61, 0.045),
    BaxterJoint("w2", (0.115975, 0.0, 0.0), (HALF_PI, 0.0, HALF_PI), -3.059, 3.059, 4.0, 15.0, 0.35, 0.04),
)

#: hand frame origin after w2 [m]
HAND_XYZ = (0.0, 0.0, 0.11355)
#: electric gripper: end point 0.025 m along z from the hand frame, then the fingers [m]
GRIPPER_BASE_LENGTH_M = 0.025
FINGER_LENGTH_M = 0.09
FINGER_MAX_OPENING_M = 0.04  # travel of each finger from the centre line [m]

#: position-servo gains per joint (kp [N m/rad], kv [N m s/rad]); chosen for stiff, well-damped tracking
SERVO_GAINS = {"s0": (900, 60), "s1": (1200, 80), "e0": (600, 40), "e1": (600, 40),
               "w0": (150, 8), "w1": (150, 8), "w2": (80, 4)}

HOME_RAD = (0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0)


def _arm_xml(arm: str) -> str:
    xyz, rpy = ARM_MOUNTS[arm]
    parts = [f'<body name="{arm}_arm_mount" pos="{fmt(xyz)}" quat="{quat_attr_from_rpy(rpy)}">']
    closers = ["</body>"]
    for i, j in enumerate(JOINTS):
        nxt = JOINTS[i + 1].xyz if i + 1 < len(JOINTS) else HAND_XYZ
        parts.append(
            f'<body name="{arm}_{j.name}_link" pos="{fmt(j.xyz)}" quat="{quat_attr_from_rpy(j.rpy)}" gravcomp="1">'
        )
        parts.append(
            f'<joint name="{arm}_{j.name}" axis="0 0 1" range="{j.lower:.9g} {j.upper:.9g}" '
            f'damping="{0.5 if i < 4 else 0.1}" armature="{0.05 if i < 4 else 0.01}"/>'
        )
        parts.append(
            capsule_between((0, 0, 0), nxt, j.radius_m, mass=f"{j.mass_kg}", material="baxter_red"
                            if i % 2 == 0 else "baxter_dark", **{"class": "robot"})
        )
        closers.append("</body>")
    # hand frame, gripper and fingers
    tip_z = GRIPPER_BASE_LENGTH_M + FINGER_LENGTH_M
    parts.append(f'<body name="{arm}_hand" pos="{fmt(HAND_XYZ)}" gravcomp="1">')
    parts.append(f'<site name="{arm}_hand" size="0.01" rgba="1 1 0 1"/>')
    parts.append(
        f'<geom type="box" size="0.035 0.055 {GRIPPER_BASE_LENGTH_M / 2:.9g}" '
        f'pos="0 0 {GRIPPER_BASE_LENGTH_M / 2:.9g}" mass="0.3" material="baxter_dark" class="robot"/>'
    )
    for side, sign in (("l", 1), ("r", -1)):
        parts.append(f'<body name="{arm}_gripper_{side}_finger" pos="0 0 {GRIPPER_BASE_LENGTH_M}" gravcomp="1">')
        parts.append(
            f'<joint name="{arm}_gripper_{side}_finger" type="slide" axis="0 {sign} 0" '
            f'range="0 {FINGER_MAX_OPENING_M}" damping="5"/>'
        )
        parts.append(
            f'<geom type="box" size="0.008 0.005 {FINGER_LENGTH_M / 2:.9g}" pos="0 {sign * 0.006} '
            f'{FINGER_LENGTH_M / 2:.9g}" mass="0.02" material="baxter_metal" class="robot"/>'
        )
        parts.append("</body>")
    parts.append(f'<body name="{arm}_gripper_tip" pos="0 0 {tip_z:.9g}">')
    parts.append(f'<site name="{arm}_gripper_tip" size="0.008" rgba="0 1 1 1"/>')
    parts.append("</body>")
    parts.append("</body>")  # hand
    parts.extend(reversed(closers))
    return "\n".join(parts)


def _actuators_xml(arm: str) -> str:
    lines = []
    for j in JOINTS:
        kp, kv = SERVO_GAINS[j.name]
        lines.append(
            f'<position name="{arm}_{j.name}" joint="{arm}_{j.name}" kp="{kp}" kv="{kv}" '
            f'forcerange="{-j.effort} {j.effort}" ctrlrange="{j.lower:.9g} {j.upper:.9g}"/>'
        )
    lines.append(
        f'<position name="{arm}_gripper" tendon="{arm}_gripper_span" kp="400" kv="20" '
        f'ctrlrange="0 {2 * FINGER_MAX_OPENING_M}" forcerange="-35 35"/>'
    )
    return "\n".join(lines)


def mjcf() -> str:
    """Stand-alone MJCF of Baxter; root body ``base`` at the world origin."""
    arms = "\n".join(_arm_xml(a) for a in ARM_MOUNTS)
    acts = "\n".join(_actuators_xml(a) for a in ARM_MOUNTS)
    tendons = "\n".join(
        f'<fixed name="{a}_gripper_span"><joint joint="{a}_gripper_l_finger" coef="1"/>'
        f'<joint joint="{a}_gripper_r_finger" coef="1"/></fixed>'
        for a in ARM_MOUNTS
    )
    equal = "\n".join(
        f'<joint joint1="{a}_gripper_l_finger" joint2="{a}_gripper_r_finger" polycoef="0 1 0 0 0"/>'
        for a in ARM_MOUNTS
    )
    return f"""<mujoco model="baxter">
  <compiler angle="radian" autolimits="true"/>
  <asset>
    <material name="baxter_red" rgba="0.72 0.12 0.10 1"/>
    <material name="baxter_dark" rgba="0.18 0.18 0.2 1"/>
    <material name="baxter_metal" rgba="0.6 0.6 0.65 1"/>
    <material name="baxter_screen" rgba="0.1 0.1 0.12 1"/>
  </asset>
  <default>
    <default class="robot"><geom contype="{ROBOT_CONTYPE}" conaffinity="{ROBOT_CONAFFINITY}" group="1"/></default>
  </default>
  <worldbody>
    <body name="base">
      <geom name="pedestal" type="cylinder" size="0.2 0.45" pos="0 0 -0.5" material="baxter_dark" class="robot"/>
      <geom name="torso" type="box" size="0.13 0.16 0.35" pos="-0.05 0 0.25" material="baxter_red" class="robot"/>
      <body name="head" pos="0.06 0 0.686">
        <geom name="head_screen" type="box" size="0.02 0.15 0.1" pos="0.09 0 0.0" quat="0.966 0 0.259 0"
              material="baxter_screen" contype="0" conaffinity="0" group="1"/>
        <site name="head_camera_mount" pos="0.2 0 0.12"/>
      </body>
      <site name="torso_camera_mount" pos="0.1 0 0.25"/>
{arms}
    </body>
  </worldbody>
  <tendon>
{tendons}
  </tendon>
  <equality>
{equal}
  </equality>
  <actuator>
{acts}
  </actuator>
</mujoco>
"""


def _arm(arm: str) -> ArmDescription:
    joints = tuple(JointSpec(f"{arm}_{j.name}", j.lower, j.upper, j.velocity, j.effort) for j in JOINTS)
    return ArmDescription(
        name=arm,
        joints=joints,
        hand_site=f"{arm}_hand",
        tip_site=f"{arm}_gripper_tip",
        gripper_actuator=f"{arm}_gripper",
        grasp_body=f"{arm}_gripper_tip",
        home_rad=HOME_RAD if arm == "left" else (-HOME_RAD[0],) + HOME_RAD[1:],
    )


#: Baxter senses joint torque by the deflection of the spring of each series elastic actuator, between the
#: gearbox and the link (Rethink SDK wiki, "Arms" and "Gravity Compensation": ``actual_effort`` comes from
#: the spring deflection sensors; the model subtracted is gravity plus the spring compensation, seed 000
#: §III-D). Motor and gearbox friction act before the spring and never reach the sensed torque; the output
#: bearings' friction does, and no value for it is published: 0, with 0.2 N m as a studied sensitivity
#: (docs/foundation.md, "Wrench estimate").
BAXTER_UNMODELLED_JOINT_FRICTION_NM = 0.0

BAXTER = RobotDescription(name="baxter", base_body="base", arms={a: _arm(a) for a in ARM_MOUNTS}, mjcf=mjcf,
                          unmodelled_joint_friction_nm=BAXTER_UNMODELLED_JOINT_FRICTION_NM)

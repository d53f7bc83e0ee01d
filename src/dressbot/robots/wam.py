"""Barrett WAM 7-DOF with a four-finger gripper proxy (seed 002).

Kinematics from the libbarrett standard DH table, ``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, followed
by the toolplate ``Rx(alpha_tool)``. In MJCF, link i is a body placed at DH frame i-1 (the previous row's
fixed transform) with its hinge about local z, so MuJoCo's forward kinematics is the DH chain exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dressbot.core.collision import ROBOT_CONAFFINITY, ROBOT_CONTYPE
from dressbot.core.transforms import quat_from_matrix, rot_x
from dressbot.robots.description import ArmDescription, JointSpec, RobotDescription
from dressbot.robots.mjcf import capsule_between, fmt


@dataclass(frozen=True)
class DHRow:
    """One standard DH row: alpha [rad], a [m], d [m], limits [rad], link mass [kg], capsule radius [m]."""

    alpha_rad: float
    a_m: float
    d_m: float
    lower: float
    upper: float
    mass_kg: float
    radius_m: float


PI = math.pi
DH: tuple[DHRow, ...] = (
    DHRow(-0.5 * PI, 0.0, 0.0, -2.6, 2.6, 10.8, 0.09),
    DHRow(0.5 * PI, 0.0, 0.0, -1.985, 1.985, 3.9, 0.08),
    DHRow(-0.5 * PI, 0.045, 0.55, -2.8, 2.8, 1.9, 0.06),
    DHRow(0.5 * PI, -0.045, 0.0, -0.9, PI, 2.4, 0.05),
    DHRow(-0.5 * PI, 0.0, 0.30, -4.8, 1.3, 0.1, 0.045),
    DHRow(0.5 * PI, 0.0, 0.0, -1.5707, 1.5707, 0.4, 0.04),
    DHRow(-0.5 * PI, 0.0, 0.0609, -2.95, 2.95, 0.1, 0.035),
)
TOOLPLATE_ALPHA_RAD = 0.5 * PI
HOME_RAD = (0.0, -1.9, 0.0, 3.14, 0.0, 0.0, 0.0)
#: velocity [rad/s] and torque [N m] limits used by the safety monitor (conservative, per joint)
VELOCITY_LIMITS = (2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0)
EFFORT_LIMITS = (60.0, 60.0, 45.0, 30.0, 10.0, 10.0, 3.0)
SERVO_GAINS = ((800, 60), (1200, 80), (400, 30), (400, 30), (60, 4), (60, 4), (20, 1.5))
FINGER_LENGTH_M = 0.07


def fixed_transform(row: DHRow) -> np.ndarray:
    """``Tz(d) Tx(a) Rx(alpha)`` of one DH row (4, 4)."""
    T = np.eye(4)
    T[:3, :3] = rot_x(row.alpha_rad)
    T[:3, 3] = (row.a_m, 0.0, row.d_m)
    return T


def mjcf() -> str:
    """Stand-alone MJCF of the WAM; root body ``wam_base`` is the WAM base frame."""
    parts: list[str] = [
        '<body name="wam_base">',
        '<geom type="cylinder" size="0.12 0.17" pos="0 0 -0.17" material="wam_white" class="robot"/>',
    ]
    T_prev = np.eye(4)
    for i, row in enumerate(DH):
        pos = T_prev[:3, 3]
        quat = quat_from_matrix(T_prev[:3, :3])
        parts.append(f'<body name="wam_link{i + 1}" pos="{fmt(pos)}" quat="{fmt(quat)}" gravcomp="1">')
        parts.append(
            f'<joint name="wam_j{i + 1}" axis="0 0 1" range="{row.lower:.9g} {row.upper:.9g}" '
            f'damping="{0.8 if i < 4 else 0.1}" armature="{0.05 if i < 4 else 0.01}"/>'
        )
        T_row = fixed_transform(row)
        end = T_row[:3, 3]
        # link geometry spans from this joint to the next frame origin (d along z, then a along x)
        mid = np.array([0.0, 0.0, row.d_m])
        parts.append(
            capsule_between(
                (0, 0, 0),
                mid,
                row.radius_m,
                mass=f"{row.mass_kg / 2:.4g}",
                material="wam_white" if i % 2 else "wam_grey",
                **{"class": "robot"},
            )
        )
        parts.append(
            capsule_between(
                mid,
                end,
                row.radius_m * 0.9,
                mass=f"{row.mass_kg / 2:.4g}",
                material="wam_grey",
                **{"class": "robot"},
            )
        )
        T_prev = T_row
    # toolplate = last DH row's fixed transform, then Rx(alpha_tool)
    T_tool = T_prev @ np.block(
        [[rot_x(TOOLPLATE_ALPHA_RAD), np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]
    )
    parts.append(
        f'<body name="wam_toolplate" pos="{fmt(T_tool[:3, 3])}" quat="{fmt(quat_from_matrix(T_tool[:3, :3]))}" '
        'gravcomp="1">'
    )
    parts.append('<site name="wam_toolplate" size="0.01" rgba="1 1 0 1"/>')
    # four-finger gripper proxy: a palm and four fingers closing about the toolplate z axis
    parts.append(
        '<geom type="cylinder" size="0.045 0.02" pos="0 0 0.02" mass="0.5" material="wam_grey" class="robot"/>'
    )
    for k in range(4):
        ang = k * PI / 2 + PI / 4
        c, s = math.cos(ang), math.sin(ang)
        parts.append(f'<body name="wam_finger{k + 1}" pos="{0.03 * c:.6g} {0.03 * s:.6g} 0.04" gravcomp="1">')
        parts.append(
            f'<joint name="wam_finger{k + 1}" type="hinge" axis="{-s:.6g} {c:.6g} 0" range="-0.2 1.2" damping="0.5"/>'
        )
        parts.append(
            capsule_between(
                (0, 0, 0),
                (0, 0, FINGER_LENGTH_M),
                0.008,
                mass="0.03",
                material="wam_white",
                **{"class": "robot"},
            )
        )
        parts.append("</body>")
    parts.append(f'<body name="wam_gripper_tip" pos="0 0 {0.04 + FINGER_LENGTH_M:.6g}">')
    parts.append('<site name="wam_gripper_tip" size="0.008" rgba="0 1 1 1"/></body>')
    parts.append("</body>")  # toolplate
    parts.extend(["</body>"] * len(DH))
    parts.append("</body>")  # base
    body = "\n".join(parts)
    acts = "\n".join(
        f'<position name="wam_j{i + 1}" joint="wam_j{i + 1}" kp="{kp}" kv="{kv}" '
        f'forcerange="{-EFFORT_LIMITS[i]} {EFFORT_LIMITS[i]}" ctrlrange="{r.lower:.9g} {r.upper:.9g}"/>'
        for i, (r, (kp, kv)) in enumerate(zip(DH, SERVO_GAINS, strict=True))
    )
    finger_tendon = "".join(f'<joint joint="wam_finger{k + 1}" coef="0.25"/>' for k in range(4))
    equal = "\n".join(
        f'<joint joint1="wam_finger1" joint2="wam_finger{k + 1}" polycoef="0 1 0 0 0"/>' for k in (1, 2, 3)
    )
    return f"""<mujoco model="wam">
  <compiler angle="radian" autolimits="true"/>
  <asset>
    <material name="wam_white" rgba="0.88 0.88 0.86 1"/>
    <material name="wam_grey" rgba="0.35 0.36 0.38 1"/>
  </asset>
  <default>
    <default class="robot"><geom contype="{ROBOT_CONTYPE}" conaffinity="{ROBOT_CONAFFINITY}" group="1"/></default>
  </default>
  <worldbody>
{body}
  </worldbody>
  <tendon><fixed name="wam_gripper_span">{finger_tendon}</fixed></tendon>
  <equality>
{equal}
  </equality>
  <actuator>
{acts}
    <position name="wam_gripper" tendon="wam_gripper_span" kp="20" kv="1" ctrlrange="-0.2 1.2" forcerange="-5 5"/>
  </actuator>
</mujoco>
"""


WAM = RobotDescription(
    name="wam",
    base_body="wam_base",
    arms={
        "arm": ArmDescription(
            name="arm",
            joints=tuple(
                JointSpec(f"wam_j{i + 1}", r.lower, r.upper, VELOCITY_LIMITS[i], EFFORT_LIMITS[i])
                for i, r in enumerate(DH)
            ),
            hand_site="wam_toolplate",
            tip_site="wam_gripper_tip",
            gripper_actuator="wam_gripper",
            grasp_body="wam_gripper_tip",
            home_rad=HOME_RAD,
        )
    },
    mjcf=mjcf,
    # The WAM's joint torques come from its motor currents through the cable drives, so the drives' friction
    # sits inside the sensed torque and the model does not know it: 0.2 N m is our choice (no published
    # value for the cable transmissions' Coulomb friction at the joints); docs/foundation.md.
    unmodelled_joint_friction_nm=0.2,
)

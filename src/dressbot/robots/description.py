"""Kinematic facts shared by the robot models: joints, limits, arms, named sites."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from dressbot.core.errors import InputError


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint.

    Attributes:
        name: joint name in the MJCF (prefixed with the arm, e.g. ``left_s0``).
        lower_rad, upper_rad: position limits [rad].
        velocity_limit_rad_s: velocity limit [rad/s].
        effort_limit_nm: torque limit [N m].
    """

    name: str
    lower_rad: float
    upper_rad: float
    velocity_limit_rad_s: float
    effort_limit_nm: float


@dataclass(frozen=True)
class ArmDescription:
    """One arm: its joints (base to tip), the hand frame site and the gripper.

    Attributes:
        name: arm name (``left``/``right`` for Baxter, ``arm`` for the WAM).
        joints: the 7 joints, base to tip.
        hand_site: site at the hand frame (Baxter ``<arm>_hand``; WAM toolplate).
        tip_site: site at the gripper's grasp point (between the finger tips).
        gripper_actuator: actuator driving the gripper opening (0 closed .. 1 open).
        grasp_body: body to which grasped objects are welded.
        home_rad: home joint vector [rad].
    """

    name: str
    joints: tuple[JointSpec, ...]
    hand_site: str
    tip_site: str
    gripper_actuator: str
    grasp_body: str
    home_rad: tuple[float, ...]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)


@dataclass(frozen=True)
class RobotDescription:
    """A robot: its arms, base body and a function producing its MJCF document.

    Attributes:
        unmodelled_joint_friction_nm: Coulomb joint friction [N m] that acts where the robot senses its
            joint torques but that its dynamics model does not subtract: the default of the simulated
            wrench estimate's model error (``control.wrench.WrenchEstimatorConfig.friction_nm``).
    """

    name: str
    base_body: str
    arms: dict[str, ArmDescription]
    mjcf: Callable[[], str]
    unmodelled_joint_friction_nm: float = 0.0

    def arm(self, name: str | None = None) -> ArmDescription:
        """The arm called ``name`` (the only arm if ``None`` and the robot has one)."""
        if name is None:
            if len(self.arms) == 1:
                return next(iter(self.arms.values()))
            raise InputError(f"{self.name} has arms {', '.join(self.arms)}: choose one with --arm")
        if name not in self.arms:
            raise InputError(f"{self.name} has no arm {name!r}; arms: {', '.join(self.arms)}")
        return self.arms[name]


def robot_names() -> tuple[str, ...]:
    """Names accepted by :func:`get_robot`."""
    return ("baxter", "wam")


def get_robot(name: str) -> RobotDescription:
    """The description of robot ``name`` (``baxter`` or ``wam``)."""
    key = name.lower()
    if key == "baxter":
        from dressbot.robots.baxter import BAXTER

        return BAXTER
    if key == "wam":
        from dressbot.robots.wam import WAM

        return WAM
    raise InputError(f"unknown robot {name!r}; choose from {', '.join(robot_names())}")

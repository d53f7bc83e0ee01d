"""Robot motion of the shoe assistant (seed 002, §II-C7): delivery pose eqs. (4)-(7), approach
through directional points above a marker, and a kinematic WAM that times its Cartesian moves.

All positions are in the robot (WAM base) frame [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_vector
from dressbot.hri.pointing import planar_angle
from dressbot.tasks.shoe.config import MotionConfig
from dressbot.tasks.shoe.personalization import DeliveryOffset

F64 = NDArray[np.float64]


def knee_ankle_angle(p_ankle: ArrayLike, p_knee: ArrayLike) -> float:
    """Eqs. (4)-(6): angle beta of the ankle relative to the knee from the robot's x axis [rad]."""
    a = check_vector(p_ankle, "p_ankle", 3)
    k = check_vector(p_knee, "p_knee", 3)
    p_a_k = a - k  # seed 002, eq. (4)
    return planar_angle(float(p_a_k[0]), float(p_a_k[1]))  # eqs. (5)-(6)


def delivery_position(p_ankle: ArrayLike, p_knee: ArrayLike, offset: DeliveryOffset) -> F64:
    """Eq. (7): gripper position d_xy beyond the ankle along the knee->ankle axis and d_z above it.

    Args:
        p_ankle: (3,) right ankle [m].
        p_knee: (3,) right knee [m].
        offset: delivery offsets (d_xy, d_z).

    Returns:
        p_r: (3,) end-effector position [m].
    """
    a = check_vector(p_ankle, "p_ankle", 3)
    beta = knee_ankle_angle(a, p_knee)
    return np.array([
        a[0] + offset.d_xy_m * math.cos(beta),  # seed 002, eq. (7)
        a[1] + offset.d_xy_m * math.sin(beta),
        a[2] + offset.d_z_m,
    ])


def approach_waypoints(p_marker: ArrayLike, approach_height_m: float) -> list[F64]:
    """Directional points to grasp the ribbon from above: above the marker, then down to it (§II-C7)."""
    m = check_vector(p_marker, "p_marker", 3)
    return [m + np.array([0.0, 0.0, approach_height_m]), m.copy()]


class ShoeRobot(Protocol):
    """What the assistant needs from a robot (kinematic model, simulated WAM or a real adapter)."""

    def tip_position(self) -> F64:
        """Gripper tip in the robot frame (3,) [m]."""
        ...

    def move_through(self, points: list[F64]) -> float:
        """Move the tip through ``points`` in compliant mode; returns the time taken [s]."""
        ...

    def close_gripper(self) -> float:
        """Grasp; returns the time taken [s]."""
        ...

    def open_gripper(self) -> float:
        """Release; returns the time taken [s]."""
        ...

    def halt(self) -> None:
        """Stop any motion now (user stop/abort)."""
        ...


@dataclass
class KinematicRobot:
    """A kinematic WAM: straight-line Cartesian moves at constant speed (no dynamics).

    Used by the simulated study and by ``dressbot shoe assist`` when no MuJoCo world is requested. The
    reachability of targets is not checked here (see :class:`dressbot.tasks.shoe.sim_robot.SimWamRobot`).

    Attributes:
        config: speeds, home pose and grasp time.
        p_tip: current tip position (3,) [m].
        travelled_m: total path length so far [m].
    """

    config: MotionConfig = field(default_factory=MotionConfig)
    p_tip: F64 = field(default_factory=lambda: np.zeros(3))
    travelled_m: float = 0.0
    gripper_closed: bool = False

    def __post_init__(self) -> None:
        if not np.any(self.p_tip):
            self.p_tip = np.array(self.config.home_m, dtype=float)

    def tip_position(self) -> F64:
        return self.p_tip.copy()

    def move_through(self, points: list[F64]) -> float:
        t = 0.0
        for p in points:
            q = np.asarray(p, dtype=float)
            d = float(np.linalg.norm(q - self.p_tip))
            t += d / self.config.speed_m_s
            self.travelled_m += d
            self.p_tip = q.copy()
        return t

    def close_gripper(self) -> float:
        self.gripper_closed = True
        return self.config.grasp_time_s

    def open_gripper(self) -> float:
        self.gripper_closed = False
        return self.config.grasp_time_s

    def halt(self) -> None:
        return None

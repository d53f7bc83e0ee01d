"""The interfaces between task code and the world: a simulator or a real-robot adapter implements them.

Task code talks to an arm through :class:`ArmInterface` and to a camera through :class:`CameraInterface`;
``dressbot.sim`` implements both on MuJoCo, and a ROS adapter (or a recorded log) can implement them
for real hardware without touching task code.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]


class Pose(NamedTuple):
    """A rigid pose: position ``p`` (3,) [m] and rotation ``R`` (3, 3), both in the world frame."""

    p: F64
    R: F64


@runtime_checkable
class ArmInterface(Protocol):
    """One manipulator arm with a gripper."""

    name: str
    joint_names: tuple[str, ...]

    def q(self) -> F64:
        """Joint positions (n,) [rad]."""
        ...

    def qd(self) -> F64:
        """Joint velocities (n,) [rad/s]."""
        ...

    def tip_pose(self) -> Pose:
        """Pose of the gripper grasp point in the world frame."""
        ...

    def jacobian(self) -> F64:
        """Geometric Jacobian (6, n) of the grasp point, rows [linear; angular], world frame."""
        ...

    def command_joint_velocities(self, qd_rad_s: F64) -> F64:
        """Command joint velocities (n,) [rad/s]; returns the command actually applied after safety limits."""
        ...

    def estimated_wrench(self) -> F64:
        """Estimated external wrench (6,) [N, N m] at the grasp point, world frame, filtered."""
        ...

    def open_gripper(self) -> None: ...

    def close_gripper(self) -> None: ...


@runtime_checkable
class CameraInterface(Protocol):
    """A calibrated RGB-D camera with a pinhole model; the optical frame has z forward, x right, y down."""

    name: str
    width: int
    height: int

    @property
    def K(self) -> F64:
        """Intrinsic matrix (3, 3) [px]."""
        ...

    @property
    def T_world_camera(self) -> F64:
        """Pose (4, 4) of the optical frame in the world."""
        ...

    def rgb(self) -> NDArray[np.uint8]:
        """Colour image (H, W, 3) uint8."""
        ...

    def depth(self) -> NDArray[np.float32]:
        """Depth image (H, W) [m] along the optical axis; 0 where there is no return."""
        ...

    def rgbd(self) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """Colour and depth images of the same instant (as :meth:`rgb` and :meth:`depth`)."""
        ...

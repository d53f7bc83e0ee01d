"""The one door from task code to the world: the robot protocol and the camera protocol.

Task code drives an arm only through :class:`Arm` and :class:`Robot`, and sees through
:class:`CameraInterface`. Three backends implement them today — the MuJoCo Baxter and WAM
(:class:`dressbot.sim.robot.MujocoRobot`) and the kinematic ablation
(:class:`dressbot.sim.kinematic.KinematicRobot`) — and a ROS 1 adapter for the real Baxter and WAM
implements the same methods from what those robots publish (see ``docs/architecture-notes.md``, "The
robot protocol", for each method's meaning on each robot).

Conventions, on every backend:

* Frames: poses, Jacobians and wrenches are in the **world frame** of the scene (on a real robot: the
  robot's base frame composed with :meth:`Robot.base_pose`); rows of a Jacobian are [linear; angular].
* Units: metres, radians, seconds, newtons.
* Wrench sign: :meth:`Arm.estimated_wrench` is the wrench the *environment applies to the end effector*
  (Baxter's ``endpoint_state.wrench`` convention): a garment pulling the gripper down gives ``F_z < 0``.
* Commands: :meth:`Arm.command_joint_velocities` is held until the next command, :meth:`Arm.halt`, or
  :attr:`Robot.command_timeout_s` without a new command, after which the arm holds position (Baxter's
  0.2 s joint-command timeout, the WAM's 0.3 s). Every command passes the robot's one
  :class:`~dressbot.control.safety.SafetyMonitor` first.
* Time: a task never steps a world. It runs its loop against the robot's clock: command, then
  :meth:`Robot.step` (one control period: one ``rate.sleep()`` on a real robot, the physics of one
  period in a simulator), then read. :meth:`Robot.now` is monotone.
* Simulator-only conveniences (teleporting joints for scene set-up, garment couplings, true forces) are
  not protocol methods: they live on :attr:`Robot.sim`, which is ``None`` on a real robot.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.geometry import Pose

F64 = NDArray[np.float64]
__all__ = ["Arm", "CameraInterface", "GarmentCoupling", "GraspStatus", "GripperState", "JointLimits", "JointState",
           "MoveResult", "Pose", "Robot"]


class GraspStatus(StrEnum):
    """What a gripper reports (Baxter's gripper state: position/force/gripping; BarrettHand: closed)."""

    OPEN = "open"
    CLOSED_EMPTY = "closed_empty"  # closed, but nothing between the fingers (a missed grasp)
    HOLDING = "holding"  # closed on an object or on fabric


@dataclass(frozen=True)
class JointLimits:
    """Joint limits of one arm: positions [rad] and speeds [rad/s], each (n,)."""

    lower_rad: F64
    upper_rad: F64
    velocity_rad_s: F64


class JointState(NamedTuple):
    """A time-stamped joint state (``sensor_msgs/JointState`` of one arm)."""

    stamp_s: float
    q_rad: F64
    qd_rad_s: F64


class MoveResult(NamedTuple):
    """Outcome of :meth:`Robot.move_joints`: whether every arm reached its target, the time taken [s],
    the largest remaining joint error [rad], and whether ``should_stop`` ended the move early."""

    reached: bool
    duration_s: float
    max_error_rad: float
    interrupted: bool


@runtime_checkable
class Arm(Protocol):
    """One manipulator arm with its gripper, as every backend offers it."""

    name: str
    joint_names: tuple[str, ...]
    limits: JointLimits

    def joint_state(self) -> JointState:
        """Latest stamped joint state. Raises ``RobotConnectionError`` if it is stale (real robots)."""
        ...

    def q(self) -> F64:
        """Joint positions (n,) [rad] (of :meth:`joint_state`)."""
        ...

    def qd(self) -> F64:
        """Joint velocities (n,) [rad/s] (of :meth:`joint_state`)."""
        ...

    def tip_pose(self) -> Pose:
        """Pose of the gripper's grasp point, world frame."""
        ...

    def jacobian(self) -> F64:
        """Geometric Jacobian (6, n) of the grasp point, rows [linear; angular], world frame."""
        ...

    def command_joint_velocities(self, qd_rad_s: ArrayLike) -> F64:
        """Command joint velocities (n,) [rad/s]; returns the command applied after the safety monitor.

        Raises:
            SafetyStop: the monitor tripped (force, workspace, invalid command, user stop); the arm holds.
        """
        ...

    def halt(self) -> None:
        """Zero the command now and hold the current position."""
        ...

    def open_gripper(self) -> None: ...

    def close_gripper(self) -> None: ...

    def grasp_status(self) -> GraspStatus:
        """What the gripper holds now."""
        ...

    def estimated_wrench(self) -> F64:
        """Estimated external wrench (6,) [N, N m] on the end effector at the grasp point, world frame."""
        ...


@runtime_checkable
class Robot(Protocol):
    """A robot: its arms, its base frame, its clock and its safety monitor."""

    name: str  # "baxter" | "wam"
    control_period_s: float
    command_timeout_s: float

    @property
    def arms(self) -> Mapping[str, Arm]:
        """The arms by name."""
        ...

    def arm(self, name: str) -> Arm:
        """The arm called ``name`` (Baxter ``left``/``right``, WAM ``arm``)."""
        ...

    def base_pose(self) -> Pose:
        """Pose of the robot's base frame in the world."""
        ...

    def now(self) -> float:
        """The robot's clock [s] (simulated time, or ROS time)."""
        ...

    def step(self) -> None:
        """Wait one control period (the simulators advance their physics by it)."""
        ...

    def move_joints(self, targets_rad: Mapping[str, ArrayLike], duration_s: float | None = None,
                    should_stop: Callable[[], bool] | None = None) -> MoveResult:
        """Blocking joint-space move of the named arms to ``targets_rad`` through the velocity path."""
        ...

    def request_stop(self, reason: str = "user_stop", detail: str = "") -> None:
        """Latch a stop of every arm ("stop"/"abort"): the next command raises ``SafetyStop``."""
        ...

    @property
    def sim(self) -> Any:
        """Simulator-only access (set-up teleport, garment couplings, truth), or None on a real robot."""
        ...

    def close(self) -> None:
        """Release resources (GL contexts, ROS connections)."""
        ...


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


# -- the simulator side: what a world offers garments (not part of the robot protocol) ----------------


class GripperState(NamedTuple):
    """What a garment model reads of one gripper at a world step (world frame)."""

    p_world_m: F64
    R_world: F64
    v_world_m_s: F64
    closed: bool


@runtime_checkable
class GarmentCoupling(Protocol):
    """A garment model advanced by the world's step (:meth:`SimulatorAccess.add_garment`).

    After every step the world hands it the grippers' states and applies the forces it returns to the
    grippers during the next step (explicit coupling with a one-step lag), so that the arm dynamics and
    the wrench estimate see them. Task code changes a garment only by moving and closing grippers.
    """

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, GripperState]) -> Mapping[str, F64]:
        """Advance the garment by ``dt_s`` [s]; return the force (3,) [N] it applies to each gripper."""
        ...

    def holds(self, arm: str) -> bool:
        """Whether gripper ``arm`` holds fabric (its grasp status)."""
        ...

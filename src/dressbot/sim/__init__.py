"""The MuJoCo world and the robot protocol: scene composition, deterministic stepping, the robot
backends (MuJoCo Baxter/WAM, kinematic ablation) and RGB-D cameras.

Importing this package selects an offscreen GL backend (EGL, else OSMesa) unless ``MUJOCO_GL`` is set.
"""

from dressbot.core.gl import check_gl, configure_gl

configure_gl()
check_gl()

from dressbot.robots.model import RobotKinematics  # noqa: E402
from dressbot.sim.camera import CameraSpec, SimCamera, deproject, intrinsics_from_fovy, project  # noqa: E402
from dressbot.sim.interfaces import (  # noqa: E402
    Arm,
    CameraInterface,
    GarmentCoupling,
    GraspStatus,
    GripperState,
    JointLimits,
    JointState,
    MoveResult,
    Pose,
    Robot,
)
from dressbot.sim.kinematic import KinematicRobot, KinematicTracking  # noqa: E402
from dressbot.sim.robot import MujocoRobot, SimulatorAccess  # noqa: E402
from dressbot.sim.world import SceneBuilder, SimArm, World, look_at, rotation_tuple  # noqa: E402

__all__ = [
    "Arm",
    "CameraInterface",
    "CameraSpec",
    "GarmentCoupling",
    "GraspStatus",
    "GripperState",
    "JointLimits",
    "JointState",
    "KinematicRobot",
    "KinematicTracking",
    "MoveResult",
    "MujocoRobot",
    "Pose",
    "Robot",
    "RobotKinematics",
    "SceneBuilder",
    "SimArm",
    "SimCamera",
    "SimulatorAccess",
    "World",
    "deproject",
    "intrinsics_from_fovy",
    "look_at",
    "project",
    "rotation_tuple",
]

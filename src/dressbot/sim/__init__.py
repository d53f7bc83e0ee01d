"""The MuJoCo world: scene composition, deterministic stepping, simulated arms and RGB-D cameras.

Importing this package selects an offscreen GL backend (EGL, else OSMesa) unless ``MUJOCO_GL`` is set.
"""

from dressbot.core.gl import check_gl, configure_gl

configure_gl()
check_gl()

from dressbot.sim.camera import CameraSpec, SimCamera, deproject, intrinsics_from_fovy, project  # noqa: E402
from dressbot.sim.interfaces import ArmInterface, CameraInterface, Pose  # noqa: E402
from dressbot.sim.world import SceneBuilder, SimArm, World, look_at, rotation_tuple  # noqa: E402

__all__ = [
    "ArmInterface",
    "CameraInterface",
    "CameraSpec",
    "Pose",
    "SceneBuilder",
    "SimArm",
    "SimCamera",
    "World",
    "deproject",
    "intrinsics_from_fovy",
    "look_at",
    "project",
    "rotation_tuple",
]

"""The jacket trial's scene: Baxter, the seated user and the head camera, on either robot backend.

``--robot sim`` drives the MuJoCo Baxter (:class:`~dressbot.sim.MujocoRobot`); ``--robot kinematic``
drives :class:`~dressbot.sim.KinematicRobot` (ideal joint integration, the same safety monitor and
wrench estimator), whose arms are mirrored into the same MuJoCo scene so that the head camera renders
the same images. Both are used through the robot protocol only; the scene set-up (teleporting the arms
to their start pose, posing the user) goes through ``robot.sim``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dressbot.control.safety import SafetyConfig
from dressbot.core.errors import InputError
from dressbot.humans import UpperBody
from dressbot.sim import CameraInterface, CameraSpec, KinematicRobot, MujocoRobot, Robot, SceneBuilder
from dressbot.sim.scenario import BAXTER_HEAD_TOPVIEW
from dressbot.tasks.jacket import ROBOT_BACKENDS
from dressbot.tasks.jacket.topview import TopViewCameraConfig
from dressbot.tasks.jacket.user import user_mjcf

#: Baxter's base above the floor [m]; the user and the camera are placed in its frame
BASE_HEIGHT_M = 0.93
#: Baxter arm start pose [rad] (out of the head camera's view: arms lowered beside the torso)
START_Q: dict[str, tuple[float, ...]] = {"left": (0.9, 0.9, 0.0, 0.3, 0.0, 0.4, 0.0),
                                         "right": (-0.9, 0.9, 0.0, 0.3, 0.0, 0.4, 0.0)}
#: physics timestep of the MuJoCo scene [s]
TIMESTEP_S = 0.002


class JacketScene(NamedTuple):
    """The robot (protocol) and the head camera of one trial."""

    robot: Robot
    camera: CameraInterface


def build_scene(backend: str, body: UpperBody, camera: TopViewCameraConfig, seed: int, control_period_s: float,
                force_limit_n: float | None) -> JacketScene:
    """Compose the scene and the robot of one trial.

    Args:
        backend: ``"sim"`` or ``"kinematic"``.
        body: the user (robot frame); posed later through ``robot.sim``.
        camera: the head camera (the preset's mount and intrinsics with this system's pitch).
        seed: world seed (sensor noise streams; the same for both backends).
        control_period_s: the robot's control period [s].
        force_limit_n: the safety monitor's end-effector force limit [N] (the trial stops above it).
    """
    if backend not in ROBOT_BACKENDS:
        raise InputError(f"robot: {backend!r} is not one of {', '.join(ROBOT_BACKENDS)}")
    base = (0.0, 0.0, BASE_HEIGHT_M)
    b = SceneBuilder(timestep_s=TIMESTEP_S).add_robot("baxter", pos=base)
    b.add_body_xml(user_mjcf(body, base))
    R_rc = camera.T_robot_camera()[:3, :3]
    b.add_camera(CameraSpec(name=BAXTER_HEAD_TOPVIEW.name, pos=(0.0, 0.0, 0.0),
                            R_parent_optical=tuple((float(r[0]), float(r[1]), float(r[2])) for r in R_rc),
                            fovy_deg=camera.fovy_deg, width=camera.width, height=camera.height,
                            site=BAXTER_HEAD_TOPVIEW.site))
    safety = SafetyConfig(force_limit_n=force_limit_n)
    b.safety = safety
    world = b.build(seed=seed)
    robot: Robot
    if backend == "sim":
        robot = MujocoRobot(world, "baxter", control_period_s=control_period_s)
    else:
        robot = KinematicRobot("baxter", base_pos=base, control_period_s=control_period_s, safety=safety, seed=seed,
                               scene=world)
    return JacketScene(robot, world.camera(BAXTER_HEAD_TOPVIEW.name))


def set_up_arms(robot: Robot) -> None:
    """Scene set-up: both arms at ``START_Q`` (teleported), grippers closed on the jacket's shoulder areas."""
    for name, q in START_Q.items():
        robot.sim.teleport(name, np.asarray(q))
    for name in START_Q:
        robot.arm(name).close_gripper()

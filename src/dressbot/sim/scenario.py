"""Typed scenario configuration: robot, cameras and props, with defaults from the papers, from TOML.

``build_world(ScenarioConfig(...), seed, bodies=[...])`` composes the world; people and garment proxies
are added by the task as MJCF bodies. Every field is validated when loaded (``load_config``), so a
misspelt field fails with its dotted name.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from dressbot.core.errors import ConfigError
from dressbot.core.transforms import optical_from_camera_link_rpy
from dressbot.sim.camera import CameraSpec
from dressbot.sim.world import SceneBuilder, World, look_at, rotation_tuple


@dataclass(frozen=True)
class CameraConfig:
    """A camera: position [m] plus either camera-link roll-pitch-yaw [deg] or a look-at target [m].

    Attributes:
        name: camera name.
        pos: optical centre in the parent frame (world, or the mount site) [m].
        rpy_deg: ROS ``camera_link`` roll, pitch, yaw [deg] (x forward) — used when ``look_at`` is None.
        look_at: a point the optical axis passes through [m] (parent frame).
        fovy_deg: vertical field of view [deg].
        width, height: image size [px].
        site: mount site (e.g. Baxter ``head_camera_mount``), None for world-fixed.
        depth_noise_m: standard deviation of depth noise [m].
    """

    name: str
    pos: tuple[float, float, float]
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    look_at: tuple[float, float, float] | None = None
    fovy_deg: float = 45.0
    width: int = 640
    height: int = 480
    site: str | None = None
    depth_noise_m: float = 0.0

    def validate(self) -> None:
        if not 1.0 < self.fovy_deg < 179.0:
            raise ConfigError(f"camera {self.name}.fovy_deg: expected in (1, 179), got {self.fovy_deg}")
        if self.width < 8 or self.height < 8:
            raise ConfigError(f"camera {self.name}: image size {self.width}x{self.height} is too small")

    def to_spec(self) -> CameraSpec:
        if self.look_at is not None:
            R = look_at(self.pos, self.look_at)
        else:
            R = optical_from_camera_link_rpy(np.radians(self.rpy_deg))
        return CameraSpec(self.name, self.pos, rotation_tuple(R), self.fovy_deg, self.width, self.height,
                          site=self.site, depth_noise_m=self.depth_noise_m)


@dataclass(frozen=True)
class PropConfig:
    """A static prop (table, platform, support): a primitive geom.

    Attributes:
        name: geom name.
        shape: ``box`` (size = half extents), ``cylinder`` (radius, half height), ``sphere`` (radius).
        size: shape parameters [m].
        pos: centre [m]; yaw_deg: rotation about z [deg]; rgba: colour.
    """

    name: str
    shape: Literal["box", "cylinder", "sphere"] = "box"
    size: tuple[float, ...] = (0.3, 0.3, 0.02)
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    rgba: tuple[float, float, float, float] = (0.55, 0.45, 0.35, 1.0)

    def to_xml(self) -> str:
        c, s = math.cos(math.radians(self.yaw_deg) / 2), math.sin(math.radians(self.yaw_deg) / 2)
        size = " ".join(f"{v:.6g}" for v in self.size)
        pos = " ".join(f"{v:.6g}" for v in self.pos)
        rgba = " ".join(f"{v:.6g}" for v in self.rgba)
        return (f'<body name="{self.name}" pos="{pos}" quat="{c:.9g} 0 0 {s:.9g}"><geom name="{self.name}" '
                f'type="{self.shape}" size="{size}" rgba="{rgba}"/></body>')


@dataclass(frozen=True)
class ScenarioConfig:
    """Robot, cameras and props of one scene.

    Attributes:
        robot: ``baxter`` or ``wam``.
        robot_pos: robot base position in the world [m] (Baxter's ``base`` frame sits 0.93 m above the
            floor on its pedestal).
        robot_yaw_deg: robot base yaw [deg].
        timestep_s: physics timestep [s].
        cameras: cameras of the scene.
        props: static props.
    """

    robot: Literal["baxter", "wam"] = "baxter"
    robot_pos: tuple[float, float, float] = (0.0, 0.0, 0.93)
    robot_yaw_deg: float = 0.0
    timestep_s: float = 0.002
    cameras: tuple[CameraConfig, ...] = ()
    props: tuple[PropConfig, ...] = ()


#: seed 002, §IV-A: Kinect 1 above the shoe platform, Kinect 2 facing the user (WAM base frame)
KINECT1_SEED002 = CameraConfig("kinect1", pos=(0.38, 0.07, 1.16), rpy_deg=(139.0, 80.0, 37.0), fovy_deg=43.0)
KINECT2_SEED002 = CameraConfig("kinect2", pos=(2.03, 0.57, 0.53), rpy_deg=(0.0, 0.0, 121.0), fovy_deg=60.0,
                               width=512, height=424)


def build_world(config: ScenarioConfig, seed: int = 0, bodies: Iterable[str] = (),
                builder: SceneBuilder | None = None) -> World:
    """Compose and compile the world of ``config`` plus extra MJCF ``bodies`` (people, garment proxies)."""
    b = builder or SceneBuilder(timestep_s=config.timestep_s)
    b.add_robot(config.robot, pos=config.robot_pos, yaw_rad=math.radians(config.robot_yaw_deg))
    for prop in config.props:
        b.add_body_xml(prop.to_xml())
    for body in bodies:
        b.add_body_xml(body)
    for cam in config.cameras:
        b.add_camera(cam.to_spec())
    return b.build(seed=seed)


__all__ = ["KINECT1_SEED002", "KINECT2_SEED002", "CameraConfig", "PropConfig", "ScenarioConfig", "build_world"]



#: seed 003: an Xtion-like top-view RGB-D camera on Baxter's head, 640x480 (58 x 45 deg field of view),
#: looking down at the space in front of the robot where the user sits; pitched 58 deg down, where the
#: jacket system measured the user's hands in view in 70-100 % of frames (0-55 % at 75 deg), docs/jacket.md
BAXTER_HEAD_TOPVIEW = CameraConfig("head_topview", pos=(0.0, 0.0, 0.0), rpy_deg=(0.0, 58.0, 0.0), fovy_deg=45.0,
                                   site="head_camera_mount")
#: seed 000: a RealSense L515-like RGB-D camera on Baxter's torso, looking at the hand in front (55 deg vertical)
BAXTER_TORSO_L515 = CameraConfig("torso_l515", pos=(0.0, 0.0, 0.0), rpy_deg=(0.0, 30.0, 0.0), fovy_deg=55.0,
                                 site="torso_camera_mount")
__all__ += ["BAXTER_HEAD_TOPVIEW", "BAXTER_TORSO_L515"]

"""The MuJoCo scene of seed 002 (§IV-A, Fig. 2): WAM, shoe platform with four marked shoes, seated
user, Kinect 1 above the platform and Kinect 2 facing the user.

Frames: world floor at z = 0; the robot (WAM base) frame is the world translated by
``SceneConfig.robot_base_z_m`` upwards, so every paper coordinate (robot frame) maps to the world by
adding that height.

Marker paint: the rendered marker colours are chosen inside the Table III ranges under the scene's
lighting (the paper measured its ranges from its own markers; here the paint is the given, the ranges
are the paper's).
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from dressbot.core.transforms import make_transform
from dressbot.sim.scenario import KINECT1_SEED002, CameraConfig
from dressbot.sim.world import SceneBuilder, World
from dressbot.tasks.shoe.config import SceneConfig
from dressbot.tasks.shoe.shoe_fit import Shoe

F64 = NDArray[np.float64]

#: marker paint as OpenCV HSV (H 0-179, S, V 0-255) inside the Table III ranges; V is set high because
#: the renderer's lighting darkens the paint (measured ~0.75-0.85 of the paint's V on the platform)
MARKER_PAINT_HSV: dict[str, tuple[int, int, int]] = {
    "blue": (104, 115, 235),
    "red": (173, 185, 235),
    "green": (53, 100, 235),
    "yellow": (25, 140, 235),
}


def paint_rgba(color: str) -> tuple[float, float, float, float]:
    """RGBA [0, 1] of a marker's paint."""
    h, s, v = MARKER_PAINT_HSV[color]
    r, g, b = colorsys.hsv_to_rgb(h / 180.0, s / 255.0, v / 255.0)
    return (r, g, b, 1.0)


def T_world_robot(scene: SceneConfig) -> F64:
    """(4, 4) pose of the robot (WAM base) frame in the world."""
    return make_transform(np.eye(3), np.array([0.0, 0.0, scene.robot_base_z_m]))


def robot_to_world(scene: SceneConfig, p_robot: F64) -> F64:
    """Robot-frame point(s) (..., 3) to world."""
    return np.asarray(p_robot, dtype=float) + np.array([0.0, 0.0, scene.robot_base_z_m])


def world_to_robot(scene: SceneConfig, p_world: F64) -> F64:
    """World point(s) (..., 3) to the robot frame."""
    return np.asarray(p_world, dtype=float) - np.array([0.0, 0.0, scene.robot_base_z_m])


def shoes_xml(scene: SceneConfig) -> str:
    """MJCF of the platform and the four shoes (free bodies ``shoe_<color>``) with ribbons and markers."""
    h_w = scene.robot_base_z_m + scene.platform_h_m
    cx, cy = scene.platform_center_xy_m
    parts = [
        f'<body name="shoe_platform" pos="{cx:.4f} {cy:.4f} {h_w / 2:.4f}">'
        f'<geom name="shoe_platform" type="box" size="0.17 0.36 {h_w / 2:.4f}" rgba="0.45 0.42 0.40 1"/></body>'
    ]
    rl, rw = scene.ribbon_size_m[1] / 2, scene.ribbon_size_m[0] / 2
    ml, mw = scene.marker_size_m[1] / 2, scene.marker_size_m[0] / 2
    hz = (scene.ribbon_height_m - 0.006) / 2
    for color, p in scene.shoe_positions().items():
        x, y = p[0], p[1]
        r, g, b, _ = paint_rgba(color)
        parts.append(
            f'<body name="shoe_{color}" pos="{x:.4f} {y:.4f} {h_w + hz:.4f}"><freejoint name="shoe_{color}_free"/>'
            f'<geom name="shoe_{color}_sole" type="box" size="0.13 0.05 {hz:.4f}" rgba="0.18 0.18 0.2 1" mass="0.25"/>'
            f'<geom name="shoe_{color}_ribbon" type="box" size="{rl:.4f} {rw:.4f} 0.0015" '
            f'pos="0 0 {hz + 0.0015:.4f}" rgba="0.92 0.92 0.9 1" mass="0.005"/>'
            f'<geom name="shoe_{color}_marker" type="box" size="{ml:.4f} {mw:.4f} 0.0015" '
            f'pos="0 0 {hz + 0.0045:.4f}" rgba="{r:.4f} {g:.4f} {b:.4f} 1" mass="0.001"/>'
            f'<site name="shoe_{color}_grasp" pos="0 0 {hz + 0.006:.4f}" size="0.005" group="5"/>'
            "</body>"
        )
    return "".join(parts)


def kinect1_config(scene: SceneConfig) -> CameraConfig:
    """Kinect 1 at the paper's pose (§IV-A), in the world frame (robot frame + base height)."""
    x, y, z = KINECT1_SEED002.pos
    return replace(KINECT1_SEED002, pos=(x, y, z + scene.robot_base_z_m))


def kinect2_config(scene: SceneConfig, p_world_user: F64) -> CameraConfig:
    """Kinect 2 at the paper's position, aimed at the user's pelvis.

    The paper's orientation (0, 0, 121 deg), read as a ROS camera_link yaw, looks along (-0.52, 0.86, 0),
    away from the robot's workspace where the user's foot must be; aiming at the user from the same
    position gives a heading of about -130 deg instead (docs/shoe.md).
    """
    x, y, z = scene.kinect2_pos_m
    u = np.asarray(p_world_user, dtype=float)
    return CameraConfig("kinect2", pos=(x, y, z + scene.robot_base_z_m),
                        look_at=(float(u[0]), float(u[1]), float(u[2])), fovy_deg=60.0, width=512, height=424)


@dataclass(frozen=True)
class HangingShoes:
    """The shoes of :func:`build_scene` hanging on their ribbons in MuJoCo: the clogs' interior and the
    participant's foot capsule (segment length and radius [m])."""

    shoe: Shoe
    foot_length_m: float
    foot_radius_m: float


@dataclass
class ShoeScene:
    """A built scene and the handles the assistant needs.

    Attributes:
        world: the MuJoCo world.
        scene: its configuration.
        user: the seated user model (``dressbot.humans.SeatedUser``).
    """

    world: World
    scene: SceneConfig
    user: object

    def T_robot_camera(self, name: str) -> F64:
        """(4, 4) optical frame of camera ``name`` in the robot frame."""
        T = np.array(self.world.camera(name).T_world_camera, dtype=float)
        T[2, 3] -= self.scene.robot_base_z_m
        return T

    def marker_positions_robot(self) -> dict[str, F64]:
        """True marker (grasp-site) positions in the robot frame [m]."""
        return {c: world_to_robot(self.scene, self.world.site_position(f"shoe_{c}_grasp"))
                for c in self.scene.colors}


def build_scene(scene: SceneConfig | None = None, seed: int = 0, with_user: bool = True,
                timestep_s: float = 0.002, hanging: HangingShoes | None = None) -> ShoeScene:
    """Compose and compile the seed 002 world.

    ``hanging``: the shoes as clogs on their ribbons (``tasks.shoe.hanging_shoe``) sized for that foot,
    with the participant's mocap foot; None: the rigid shoe boxes (the default).
    """
    from dressbot.humans import SeatedUser, SeatedUserParams

    cfg = scene or SceneConfig()
    b = SceneBuilder(timestep_s=timestep_s)
    b.add_robot("wam", pos=(0.0, 0.0, cfg.robot_base_z_m))
    if hanging is None:
        b.add_body_xml(shoes_xml(cfg))
    else:
        from dressbot.tasks.shoe.hanging_shoe import hanging_shoes_mjcf

        b.add_body_xml(hanging_shoes_mjcf(cfg, hanging.shoe, hanging.foot_length_m, hanging.foot_radius_m))
    sx, sy = cfg.user_seat_world_m
    user = SeatedUser(SeatedUserParams(p_world_seat=(sx, sy, 0.0), yaw_rad=cfg.user_yaw_rad))
    if with_user:
        b.add_body_xml(user.mjcf())
    for color in cfg.colors:  # closing the gripper within reach of a marker's grasp site welds that shoe
        b.add_graspable(f"shoe_{color}", site=f"shoe_{color}_grasp")
    b.add_camera(kinect1_config(cfg).to_spec())
    pelvis = user.joint_positions(user.rest_q())["right_hip"]
    b.add_camera(kinect2_config(cfg, np.asarray(pelvis)).to_spec())
    world = b.build(seed=seed)
    return ShoeScene(world, cfg, user)


def kinect2_heading_deg(scene: SceneConfig, p_world_user: F64) -> float:
    """Horizontal heading of the aimed Kinect 2 optical axis [deg] (for the documentation)."""
    x, y, _ = scene.kinect2_pos_m
    d = np.asarray(p_world_user, dtype=float)[:2] - np.array([x, y])
    return math.degrees(math.atan2(d[1], d[0]))

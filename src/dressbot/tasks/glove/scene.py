"""The glove scene: hand, torso RGB-D camera (RealSense L515-like) and the rendered painted glove.

The camera sits on Baxter's torso looking down at the hand (pose below, world frame [m]); 55 deg
vertical field of view, 480 x 360 px. :class:`GloveRenderer` builds a small MuJoCo model of the hand
capsules (mannequin beige) and one mocap proxy per glove component in its paint colour (the palm
as a painted seam along the back of the glove), updates the
proxies from the glove state, and renders RGB and depth on demand (only when perception needs a frame).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.transforms import make_transform, quat_from_matrix
from dressbot.garments.glove import FINGER_NAMES, GloveHand, GloveModel
from dressbot.perception.glove_features import PAINT_RGB, PinholeView
from dressbot.sim.camera import intrinsics_from_fovy

F64 = NDArray[np.float64]

CAMERA_POS_M = (0.40, 0.0, 1.35)
CAMERA_TARGET_M = (0.68, 0.0, 0.95)
FOVY_DEG = 55.0
SKIN_RGBA = (0.87, 0.74, 0.62, 1.0)
GRIPPER_RGBA = (0.25, 0.25, 0.28, 1.0)
#: the glove palm is painted as a seam along its back: radius, height above the hand axis, and the gap
#: it leaves before the finger line (so the finger openings stay visible) [m]
SEAM_RADIUS_M = 0.008
PALM_HALF_WIDTH_M = 0.0435  # half the shared hand's breadth (0.087 m)
PALM_HALF_THICKNESS_M = 0.015
SEAM_HEIGHT_M = 0.016
SEAM_GAP_M = 0.02


def camera_view(width: int = 480, height: int = 360) -> PinholeView:
    """The torso camera (optical frame: z forward, x right, y down)."""
    pos = np.asarray(CAMERA_POS_M, dtype=float)
    z = np.asarray(CAMERA_TARGET_M, dtype=float) - pos
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    y = -(up - (up @ z) * z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.column_stack([x, y, z])
    return PinholeView(intrinsics_from_fovy(FOVY_DEG, width, height), make_transform(R, pos), width, height)


def _quat_z_to(d: F64) -> F64:
    z = d / max(float(np.linalg.norm(d)), 1e-12)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return quat_from_matrix(np.column_stack([x, y, z]))


def _rgba(name: str) -> str:
    r, g, b = PAINT_RGB[name]
    return f"{r / 255:.3f} {g / 255:.3f} {b / 255:.3f} 1"


def proxies_xml() -> str:
    """MJCF ``<body>`` elements of the painted glove proxies (mocap capsules, visual only)."""
    parts = []
    for name in GloveRenderer.PROXIES:
        size = f"{SEAM_RADIUS_M} 0.02" if name == "wrist" else "0.011 0.02"
        parts.append(f'<body name="p_{name}" mocap="true"><geom name="g_{name}" type="capsule" size="{size}" '
                     f'rgba="{_rgba(name)}" contype="0" conaffinity="0"/></body>')
    return "".join(parts)


class GloveRenderer:
    """Offscreen renderer of the hand and the painted glove proxies.

    Args:
        hand: the hand's components.
        view: the camera to render from.
    """

    PROXIES = ("wrist", *FINGER_NAMES)

    def __init__(self, hand: GloveHand, view: PinholeView) -> None:
        from dressbot.sim.render import configure_gl, make_camera_renderer

        configure_gl()
        import mujoco

        self.view = view
        parts = ['<mujoco><compiler angle="radian"/><visual><global offwidth="1280" offheight="960"/>'
                 '<headlight diffuse="0.6 0.6 0.6" ambient="0.35 0.35 0.35"/></visual><worldbody>',
                 '<light pos="0.4 0 2.2" dir="0.2 0 -1" diffuse="0.5 0.5 0.5"/>',
                 '<geom type="box" pos="0.85 0 0.86" size="0.25 0.25 0.02" rgba="0.55 0.55 0.58 1"/>']
        skin = " ".join(map(str, SKIN_RGBA))
        for cap in hand.fingers:
            b, t = cap.base_array, cap.tip_array
            parts.append(f'<geom type="capsule" fromto="{b[0]} {b[1]} {b[2]} {t[0]} {t[1]} {t[2]}" '
                         f'size="{cap.radius_m}" rgba="{skin}"/>')
        # the palm: a flat box from the wrist to the knuckle line
        wrist = hand.root.base_array
        knuckle = float(hand.knuckle_root_m[2])
        centre = hand.root.point_at_depth(0.5 * (knuckle + hand.root.length_m))
        half_len = 0.5 * (hand.root.length_m - knuckle)
        q = quat_from_matrix(hand.R)
        parts.append(f'<geom type="box" pos="{centre[0]} {centre[1]} {centre[2]}" quat="{q[0]} {q[1]} {q[2]} {q[3]}" '
                     f'size="{PALM_HALF_WIDTH_M} {PALM_HALF_THICKNESS_M} {half_len}" rgba="{skin}"/>')
        del wrist
        parts.append(proxies_xml())
        for arm in ("left", "right"):
            parts.append(f'<body name="grip_{arm}" mocap="true"><geom type="box" size="0.012 0.012 0.03" '
                         f'rgba="{" ".join(map(str, GRIPPER_RGBA))}" contype="0" conaffinity="0"/></body>')
        R = view.T_world_camera[:3, :3]
        p = view.T_world_camera[:3, 3]
        # MuJoCo cameras look along -z with y up: columns (x, -y, -z) of the optical frame
        xaxis, yaxis = R[:, 0], -R[:, 1]
        fovy = 2.0 * math.degrees(math.atan(0.5 * view.height / view.K[1, 1]))
        parts.append(f'<camera name="torso" pos="{p[0]} {p[1]} {p[2]}" xyaxes="{xaxis[0]} {xaxis[1]} {xaxis[2]} '
                     f'{yaxis[0]} {yaxis[1]} {yaxis[2]}" fovy="{fovy}"/>')
        parts.append("</worldbody></mujoco>")
        self.model = mujoco.MjModel.from_xml_string("".join(parts))
        self.data = mujoco.MjData(self.model)
        self._mj = mujoco
        self._renderer = make_camera_renderer(self.model, view.height, view.width)
        self._mocap = {n: self.model.body(f"p_{n}").mocapid[0] for n in self.PROXIES}
        self._grip = {a: self.model.body(f"grip_{a}").mocapid[0] for a in ("left", "right")}
        self._geom = {n: self.model.geom(f"g_{n}").id for n in self.PROXIES}
        self._camera = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "torso")

    def update(self, model: GloveModel, grippers: dict[str, F64] | None = None) -> None:
        """Place the proxies at the glove's current skeleton (and the grippers, if given)."""
        sk = model.skeleton()
        dorsal = model.hand.R[:, 1]
        for k, name in enumerate(self.PROXIES):
            c1, c2 = sk[f"c_{k + 1}_1"], sk[f"c_{k + 1}_2"]
            if name == "wrist":  # the painted seam on the back of the glove palm, ending before the finger line
                u = (c2 - c1) / max(float(np.linalg.norm(c2 - c1)), 1e-9)
                c1, c2 = c1 + SEAM_HEIGHT_M * dorsal, c2 - SEAM_GAP_M * u + SEAM_HEIGHT_M * dorsal
            mid, d = 0.5 * (c1 + c2), c2 - c1
            half = max(float(np.linalg.norm(d)) / 2.0, 1e-3)
            mid_id = self._mocap[name]
            self.data.mocap_pos[mid_id] = mid
            self.data.mocap_quat[mid_id] = _quat_z_to(d)
            gid = self._geom[name]
            if name == "wrist":
                self.model.geom_size[gid] = (SEAM_RADIUS_M, half, 0.0)
            else:
                r = model.finger_tubes[k - 1].rest_radius_m + 0.0015
                self.model.geom_size[gid] = (r, half, 0.0)
        for arm, pid in self._grip.items():
            if grippers is not None and arm in grippers:
                self.data.mocap_pos[pid] = grippers[arm] + np.array([0.0, 0.0, 0.03])
            else:
                self.data.mocap_pos[pid] = (0.3, 0.6 if arm == "left" else -0.6, 1.2)
        self._mj.mj_forward(self.model, self.data)

    def render(self) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """(RGB (H, W, 3) uint8, depth (H, W) [m]) of the current proxies."""
        rgb, depth = self._renderer.rgbd(self.data, self._camera)
        depth[depth > 5.0] = 0.0  # the far plane: no return
        return rgb, depth

    def close(self) -> None:
        self._renderer.close()


class SimGloveRenderer(GloveRenderer):
    """The glove proxies in a ``dressbot.sim`` world (Baxter + the shared hand), rendered from the
    world's torso camera (``SimCamera``); the world must hold :func:`proxies_xml` and the camera.

    Args:
        world: the ``dressbot.sim.World``.
        camera: the camera's name in the world.
    """

    def __init__(self, world: Any, camera: str) -> None:  # noqa: D107 - no GloveRenderer.__init__
        import mujoco

        self.world = world
        self.model, self.data = world.model, world.data
        self._mj = mujoco
        self._sim_camera = world.camera(camera)
        self._mocap = {n: self.model.body(f"p_{n}").mocapid[0] for n in self.PROXIES}
        self._grip: dict[str, int] = {}  # Baxter's own grippers are in the scene
        self._geom = {n: self.model.geom(f"g_{n}").id for n in self.PROXIES}

    def render(self) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        """(RGB (H, W, 3) uint8, depth (H, W) [m], 0 = no return) from the world's camera."""
        rgb, depth = self._sim_camera.rgbd()
        return rgb, depth

    def close(self) -> None:
        self.world.close()

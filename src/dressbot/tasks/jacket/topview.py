"""The top-view scene of seed 003 (§III-A, §IV-A): the head camera, the seated user, labelled frames.

A Baxter head camera (640x480, Xtion-like: 45 deg vertical field of view) looks down at a seated user
whose upper-body clothing has eight colours (L/R shoulder, upper arm, forearm, hand;
:mod:`dressbot.perception.part_labels`).  The user is the shared :class:`dressbot.humans.UpperBody`
(its segment lengths, radii, joint chain, AAOS joint ranges and right-arm limitation), placed in the
robot frame by :func:`topview_user`; its poses come from :mod:`dressbot.tasks.jacket.motions`.

Frames are rendered by the analytic ray caster :class:`dressbot.sim.raycast.RayCaster` on the body's
own primitives (:meth:`~dressbot.humans.UpperBody.posed_geoms`: capsules, the head sphere and the boxes
of torso, pelvis and hands, plus the floor plane), with exact per-pixel part labels and shading in one
pass; ``tests/tasks/jacket/test_topview_mujoco.py`` checks it against MuJoCo's depth render of the same
body.

Labels: the eight parts are the body's geoms of the same names; the eight-colour top also covers the
back of the torso (and the pelvis) in the shoulder colours, its left half in the left shoulder's colour,
its right half in the right one's; neck and head are ``HEAD_LABEL``.

Frames: the robot (base) frame is x forward, y left, z up; the user sits with their back to the robot,
facing +x, so the user's left is the robot's left.  The body's "world" frame is the robot frame here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.core.transforms import quat_from_matrix, rot_y
from dressbot.humans import BODY_SIZES, UpperBody, UpperBodyParams
from dressbot.humans.upper_body import right_arm_limitation_level
from dressbot.perception.part_labels import BACKGROUND_LABEL, HEAD_COLOUR_RGB, HEAD_LABEL, PART_COLOURS_RGB
from dressbot.sim.raycast import Primitives, RayCaster

F64 = NDArray[np.float64]

FLOOR_COLOUR_RGB = (128, 128, 128)

#: label of each of the body's geoms (``torso`` and ``pelvis`` are split into left/right halves)
GEOM_LABELS: dict[str, int] = {
    "left_shoulder": 0, "right_shoulder": 1, "left_upper_arm": 2, "right_upper_arm": 3,
    "left_forearm": 4, "right_forearm": 5, "left_hand": 6, "right_hand": 7,
    "neck": HEAD_LABEL, "head": HEAD_LABEL,
}
TRUNK_GEOMS = ("torso", "pelvis")

#: body sizes of the data sets (``dressbot.humans`` presets)
BODY_SIZE_NAMES: tuple[str, ...] = tuple(BODY_SIZES)
#: the one user of Table II and of the jacket trials (medium size, like the paper's subject)
DEFAULT_BODY_SIZE = "male_50th"


@dataclass(frozen=True)
class TopViewCameraConfig:
    """Pose and intrinsics of the head-mounted top-view camera, in the robot base frame.

    Attributes:
        position_m: optical centre [m] (Baxter ``head_camera_mount`` in the base frame, as the project's
            ``dressbot.sim.scenario.BAXTER_HEAD_TOPVIEW``).
        pitch_down_deg: tilt of the optical axis below horizontal [deg].  58 deg, not the preset's 75:
            at 75 the view ends ~0.24 m in front of a seated user's shoulders and the hands of Motions
            A-D are in view in 0-55 % of the frames; at 58, 70-100 % (measured, docs/jacket.md).
        fovy_deg: vertical field of view [deg] (Xtion PRO: 45).
        width, height: image size [px] (640x480, §IV).
        depth_noise_coeff_per_m: sigma_z = c z^2 [1/m] (Kinect-type sensors: c = 1.425e-3,
            Khoshelham & Elberink 2012); 0 for ideal depth.
        rgb_noise_std: standard deviation of additive RGB noise [0-255 levels].
    """

    position_m: tuple[float, float, float] = (0.26, 0.0, 0.806)
    pitch_down_deg: float = 58.0
    fovy_deg: float = 45.0
    width: int = 640
    height: int = 480
    depth_noise_coeff_per_m: float = 1.425e-3
    rgb_noise_std: float = 6.0

    def K(self) -> F64:
        f = 0.5 * self.height / math.tan(math.radians(self.fovy_deg) / 2.0)
        return np.array([[f, 0.0, (self.width - 1) / 2.0], [0.0, f, (self.height - 1) / 2.0], [0, 0, 1.0]])

    def T_robot_camera(self) -> F64:
        """4x4 pose of the optical frame (z forward, x right, y down) in the robot frame."""
        # optical axes at zero pitch: z = robot +x, x = robot -y, y = robot -z; then pitch down about y_robot
        R0 = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        R = rot_y(math.radians(self.pitch_down_deg)) @ R0
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = self.position_m
        return T


@dataclass(frozen=True)
class UserPlacement:
    """Where the user sits in the robot frame.

    Attributes:
        base_xy_m: horizontal position of the body's SpineBase (pelvis centre) [m]; default that of
            ``UpperBodyParams``: shoulders 0.55 m in front of the robot.
        base_height_m: SpineBase above the floor [m] (``UpperBodyParams`` default: a seated user, shoulders
            ~1.05 m up for the 50th-percentile male).
        floor_z_m: floor height in the robot frame [m] (Baxter's base is 0.93 m above the floor).
        yaw_rad: heading of the user's forward axis [rad] (0: facing +x, away from the robot).
    """

    base_xy_m: tuple[float, float] = (UpperBodyParams().p_world_base[0], UpperBodyParams().p_world_base[1])
    base_height_m: float = UpperBodyParams().p_world_base[2]
    floor_z_m: float = -0.93
    yaw_rad: float = 0.0

    def p_robot_base(self) -> tuple[float, float, float]:
        """SpineBase in the robot frame [m]."""
        return (float(self.base_xy_m[0]), float(self.base_xy_m[1]), float(self.floor_z_m + self.base_height_m))


def topview_user(size: str = DEFAULT_BODY_SIZE, right_limitation: float = 0.0,
                 placement: UserPlacement | None = None) -> UpperBody:
    """The simulated user: ``dressbot.humans.UpperBody`` in the robot frame.

    Args:
        size: ``dressbot.humans`` body size preset (``female_5th``, ``male_50th``, ``male_95th``).
        right_limitation: severity of the right-arm limitation in [0, 1]
            (``humans.upper_body.right_arm_limitation_level``; §IV-A: the user pretends a limited right arm).
        placement: where the user sits.
    """
    if size not in BODY_SIZES:
        raise InputError(f"size: {size!r} is not one of {', '.join(BODY_SIZES)}")
    pl = placement or UserPlacement()
    params = UpperBodyParams(size=size, p_world_base=pl.p_robot_base(), yaw_rad=pl.yaw_rad, label_colours=True)
    return UpperBody(right_arm_limitation_level(right_limitation, params))


class BodyGeometry(NamedTuple):
    """A batch of bodies as labelled primitives for the renderer (robot frame).

    Attributes:
        a, b: (n, C, 3) capsule end points [m] (a sphere has a == b).
        radius_m: (C,) capsule radii [m].
        label: (C,) part label (0-7) or ``HEAD_LABEL``.
        box_p_m: (n, B, 3) box centres [m].
        box_R: (n, B, 3, 3) box orientations (columns: the half-size axes).
        box_half_m: (B, 3) half sizes [m].
        box_label: (B,) labels.
    """

    a: F64
    b: F64
    radius_m: F64
    label: NDArray[np.int64]
    box_p_m: F64
    box_R: F64
    box_half_m: F64
    box_label: NDArray[np.int64]

    @classmethod
    def from_capsules(cls, a: ArrayLike, b: ArrayLike, radius_m: ArrayLike, label: ArrayLike) -> BodyGeometry:
        """Capsules only: a, b (n, C, 3) [m], radius_m (C,) [m], label (C,)."""
        A = np.asarray(a, dtype=float)
        n = A.shape[0]
        return cls(A, np.asarray(b, dtype=float), np.asarray(radius_m, dtype=float),
                   np.asarray(label, dtype=np.int64), np.zeros((n, 0, 3)), np.zeros((n, 0, 3, 3)),
                   np.zeros((0, 3)), np.zeros(0, dtype=np.int64))

    def primitives(self, index: int = 0) -> Primitives:
        """The primitives of pose ``index`` for :class:`~dressbot.sim.raycast.RayCaster`."""
        return Primitives(self.a[index], self.b[index], self.radius_m, self.label, self.box_p_m[index],
                          self.box_R[index], self.box_half_m, self.box_label)

    def shifted(self, dp_m: ArrayLike) -> BodyGeometry:
        """The same bodies translated by ``dp_m`` (3,) [m]."""
        d = np.asarray(dp_m, dtype=float)
        return self._replace(a=self.a + d, b=self.b + d, box_p_m=self.box_p_m + d)


def body_geometry(body: UpperBody, q: ArrayLike) -> BodyGeometry:
    """The labelled primitives of ``body`` at joint vectors ``q`` ((n_joints,) or (n, n_joints) [rad]).

    Capsules and spheres are the body's own; boxes too, except that torso and pelvis are each split
    into a left and a right half (same outer surface) labelled with the shoulder colours.
    """
    g = body.posed_geoms(q)
    cap_a, cap_b, cap_r, cap_l = [], [], [], []
    box_p, box_R, box_h, box_l = [], [], [], []
    for k, (name, kind) in enumerate(zip(g.names, g.kinds, strict=True)):
        if kind in ("capsule", "sphere"):
            cap_a.append(g.a_m[:, k])
            cap_b.append(g.b_m[:, k])
            cap_r.append(g.size_m[k, 0])
            cap_l.append(GEOM_LABELS[name])
        elif kind == "box" and name in TRUNK_GEOMS:
            # the half-size axis closest to the body's lateral axis (y_B) splits left from right
            y_b = np.array([-math.sin(body.params.yaw_rad), math.cos(body.params.yaw_rad), 0.0])
            ax = int(np.argmax(np.abs(g.R[0, k].T @ y_b)))
            sgn = float(np.sign(g.R[0, k][:, ax] @ y_b))
            half = g.size_m[k].copy()
            half[ax] /= 2.0
            for side_sign, lab in ((1.0, GEOM_LABELS["left_shoulder"]), (-1.0, GEOM_LABELS["right_shoulder"])):
                box_p.append(g.p_m[:, k] + side_sign * sgn * half[ax] * g.R[:, k, :, ax])
                box_R.append(g.R[:, k])
                box_h.append(half)
                box_l.append(lab)
        elif kind == "box":
            box_p.append(g.p_m[:, k])
            box_R.append(g.R[:, k])
            box_h.append(g.size_m[k])
            box_l.append(GEOM_LABELS[name])
        else:
            raise InputError(f"body_geometry: geom {name!r} of kind {kind!r} cannot be rendered")
    return BodyGeometry(np.stack(cap_a, axis=1), np.stack(cap_b, axis=1), np.array(cap_r),
                        np.array(cap_l, dtype=np.int64), np.stack(box_p, axis=1), np.stack(box_R, axis=1),
                        np.array(box_h), np.array(box_l, dtype=np.int64))


class Frame(NamedTuple):
    """One aligned RGB-D frame.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth_m: (H, W) float32 depth along the optical axis [m].
        label: (H, W) int8 true part label (renderer ground truth; -1 floor, 8 head).
    """

    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    label: NDArray[np.int8]


class TopViewRenderer:
    """RGB-D frames of capsule-and-box bodies for the head-mounted top-view camera (robot frame).

    Args:
        camera: camera configuration.
        floor_z_m: floor height in the robot frame [m] (rendered as a grey plane).
        fast: use the ray caster's numba kernel (same result as its numpy path, which is the fallback).
    """

    def __init__(self, camera: TopViewCameraConfig | None = None, floor_z_m: float = -0.93,
                 fast: bool = True) -> None:
        self.camera = camera or TopViewCameraConfig()
        self.K = self.camera.K()
        self.T_robot_camera = self.camera.T_robot_camera()
        self.floor_z_m = floor_z_m
        self.caster = RayCaster(self.K, self.T_robot_camera, self.camera.width, self.camera.height, fast=fast)
        self._colours = np.array([*PART_COLOURS_RGB, HEAD_COLOUR_RGB], dtype=float)
        # the floor plane z_robot = floor_z_m is the same in every frame
        self._floor_depth = self.caster.plane_depth((0.0, 0.0, 1.0), floor_z_m)
        self._floor_rgb = np.array(FLOOR_COLOUR_RGB, dtype=float) * 0.9

    @property
    def fast(self) -> bool:
        return self.caster.fast

    @fast.setter
    def fast(self, value: bool) -> None:
        self.caster.fast = value

    def render(self, geometry: BodyGeometry, index: int = 0, rng: np.random.Generator | None = None,
               noise: bool = True) -> Frame:
        """Render body ``index`` of ``geometry``.

        Args:
            geometry: primitive batch (robot frame).
            index: which pose of the batch.
            rng: noise generator (required when ``noise`` and the camera has noise).
            noise: add the camera's depth and RGB noise.

        Returns:
            The :class:`Frame`.
        """
        H, W = self.camera.height, self.camera.width
        depth = self._floor_depth.copy()
        label = np.full((H, W), BACKGROUND_LABEL, dtype=np.int8)
        rgb = np.broadcast_to(np.rint(self._floor_rgb).astype(np.uint8), (H, W, 3)).copy()
        hits = self.caster.cast(geometry.primitives(index), self._floor_depth, BACKGROUND_LABEL)
        if hits.depth_m.size == 0:
            return Frame(rgb, depth, label)
        # only inside the window of the hits; outside it the floor image is constant
        d_roi, l_roi, s_roi = hits.depth_m, hits.label, hits.shade
        col = np.where(l_roi[..., None] >= 0, self._colours[np.maximum(l_roi, 0)], self._floor_rgb)
        c_roi = col * s_roi[..., None]
        if noise:
            if rng is None:
                raise InputError("rng: a generator is needed to render with noise")
            body = l_roi >= 0  # the floor is removed by every consumer; its noise is not simulated
            c = self.camera.depth_noise_coeff_per_m
            if c > 0:
                zb = d_roi[body]
                d_roi[body] = zb + rng.standard_normal(zb.shape, dtype=np.float32) * c * zb**2
            if self.camera.rgb_noise_std > 0:
                cb = c_roi[body]
                c_roi[body] = cb + rng.standard_normal(cb.shape, dtype=np.float32) * self.camera.rgb_noise_std
        win = (hits.rows, hits.cols)
        depth[win] = d_roi
        label[win] = l_roi
        rgb[win] = np.clip(c_roi, 0, 255).astype(np.uint8)
        return Frame(rgb, depth, label)


def geometry_mjcf(geometry: BodyGeometry, index: int, camera: TopViewCameraConfig) -> str:
    """A stand-alone MJCF scene of body ``index`` and the top-view camera ``"top"`` (robot frame as world),
    for validating :class:`TopViewRenderer` against MuJoCo's renderer (geom order: capsules, then boxes)."""
    g = geometry
    geoms = []
    for c in range(g.radius_m.shape[0]):
        a, b, r = g.a[index, c], g.b[index, c], g.radius_m[c]
        if np.linalg.norm(b - a) < 1e-9:
            geoms.append(f'<geom type="sphere" size="{r}" pos="{a[0]} {a[1]} {a[2]}"/>')
        else:
            geoms.append(f'<geom type="capsule" size="{r}" fromto="{a[0]} {a[1]} {a[2]} {b[0]} {b[1]} {b[2]}"/>')
    for k in range(g.box_half_m.shape[0]):
        p, h = g.box_p_m[index, k], g.box_half_m[k]
        qw = quat_from_matrix(g.box_R[index, k])
        geoms.append(f'<geom type="box" size="{h[0]} {h[1]} {h[2]}" pos="{p[0]} {p[1]} {p[2]}" '
                     f'quat="{qw[0]} {qw[1]} {qw[2]} {qw[3]}"/>')
    return '<mujoco><compiler angle="radian"/>' + "".join(geoms).join(_camera_world(camera)) + "</mujoco>"


def _camera_world(camera: TopViewCameraConfig) -> tuple[str, str]:
    """MJCF text before and after the geoms of a scene seen by the top-view camera ``"top"``."""
    T = camera.T_robot_camera()
    xy = " ".join(map(str, [*T[:3, 0], *(-T[:3, 1])]))  # MuJoCo cameras look along -z with y up
    p = T[:3, 3]
    head = ('<statistic extent="1" center="0.5 0 0"/><visual><map znear="0.02" zfar="20"/>'
            f'<quality offsamples="0"/><global offwidth="{camera.width}" offheight="{camera.height}"/>'
            "</visual><worldbody>")
    tail = f'<camera name="top" pos="{p[0]} {p[1]} {p[2]}" fovy="{camera.fovy_deg}" xyaxes="{xy}"/></worldbody>'
    return head, tail


def body_mjcf(body: UpperBody, camera: TopViewCameraConfig) -> str:
    """A stand-alone MJCF scene of ``body`` itself (``UpperBody.mjcf``, visual geoms) and the camera ``"top"``;
    pose it with ``body.qpos_dict(q)``."""
    return '<mujoco><compiler angle="radian"/>' + body.mjcf(collisions=False).join(_camera_world(camera)) + "</mujoco>"

"""Top-view RGB-D frames of a user moving their arms (seed 003, §III-A and §IV-A).

A Baxter head camera (640x480, Xtion-like: 45 deg vertical field of view) looks down at a seated user
whose upper-body clothing has eight colours (L/R shoulder, upper arm, forearm, hand).  The user is the
shared :class:`dressbot.humans.UpperBody` (its segment lengths, radii, joint chain, AAOS joint ranges and
right-arm limitation), placed in the robot frame by :func:`topview_user` and posed through its joint
space: random training poses are uniform in its joint ranges (§IV-A random movements), test Motions
A-D are described by four angles per arm and mapped to its joints
(:meth:`~dressbot.humans.UpperBody.q_from_arm_angles`).

Frames are rendered by an analytic z-buffer of the body's own primitives
(:meth:`~dressbot.humans.UpperBody.posed_geoms`: capsules, the head sphere and the boxes of torso,
pelvis and hands): every pixel ray is intersected with every primitive (and the floor plane) in closed
form, inside each primitive's projected bounding box, with exact per-pixel part labels and shading in
one pass; ``tests/jacket/test_topview_mujoco.py`` checks it against MuJoCo's depth render of the same
body.

Labels: the eight parts are the body's geoms of the same names; the eight-colour top also covers the
back of the torso (and the pelvis) in the shoulder colours, its left half in the left shoulder's colour,
its right half in the right one's; neck and head are ``HEAD_LABEL``.

Frames: the robot (base) frame is x forward, y left, z up; the user sits with their back to the robot,
facing +x, so the user's left is the robot's left.  The body's "world" frame is the robot frame here.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.core.transforms import quat_from_matrix, rot_y
from dressbot.humans import BODY_SIZES, UpperBody, UpperBodyParams
from dressbot.humans.upper_body import right_arm_limitation_level

F64 = NDArray[np.float64]

#: the eight body parts of seed 003, in label order
PARTS: tuple[str, ...] = (
    "l_shoulder", "r_shoulder", "l_upper_arm", "r_upper_arm", "l_forearm", "r_forearm", "l_hand", "r_hand",
)
N_PARTS = len(PARTS)
HEAD_LABEL = 8
BACKGROUND_LABEL = -1

#: clothing colours (sRGB 0-255) of the eight parts: saturated, well apart in L*a*b*
PART_COLOURS_RGB: tuple[tuple[int, int, int], ...] = (
    (200, 30, 30), (30, 160, 40), (30, 60, 200), (230, 210, 30),
    (190, 40, 190), (30, 190, 200), (240, 130, 20), (110, 40, 150),
)
HEAD_COLOUR_RGB = (120, 85, 60)  # hair / skin
FLOOR_COLOUR_RGB = (128, 128, 128)

#: the four angles per arm that describe Motions A-D (see ``UpperBody.q_from_arm_angles``)
ARM_ANGLES = ("elevation", "horizontal", "rotation", "elbow")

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


def _ray_capsule(rd: F64, a: F64, b: F64, r: float) -> tuple[F64, F64]:
    """Nearest hit t of rays ``t * rd`` from the origin on capsule (a, b, r); (inf where missed), normals."""
    ba = b - a
    oa = -a
    baba = float(ba @ ba)
    bard = rd @ ba
    baoa = float(ba @ oa)
    rdoa = rd @ oa
    oaoa = float(oa @ oa)
    rdrd = np.einsum("ij,ij->i", rd, rd)
    t = np.full(rd.shape[0], np.inf)
    nrm = np.zeros_like(rd)
    if baba > 1e-12:
        qa = baba * rdrd - bard * bard
        qb = baba * rdoa - baoa * bard
        qc = baba * oaoa - baoa * baoa - r * r * baba
        h = qb * qb - qa * qc
        with np.errstate(invalid="ignore", divide="ignore"):
            tc = (-qb - np.sqrt(h)) / qa
        y = baoa + tc * bard
        body = (h >= 0) & (qa > 1e-15) & (y > 0) & (y < baba) & (tc > 0)
        t = np.where(body, tc, t)
        p = tc[:, None] * rd
        ax = a + (y / baba)[:, None] * ba
        nrm = np.where(body[:, None], (p - ax) / r, nrm)
    for centre in (a, b) if baba > 1e-12 else (a,):
        oc = -centre
        qb = rd @ oc
        qc = float(oc @ oc) - r * r
        h = qb * qb - rdrd * qc
        with np.errstate(invalid="ignore"):
            ts = (-qb - np.sqrt(h)) / rdrd
        hit = (h >= 0) & (ts > 0) & (ts < t)
        t = np.where(hit, ts, t)
        nrm = np.where(hit[:, None], (ts[:, None] * rd - centre) / r, nrm)
    return t, nrm


def _ray_box(rd: F64, c: F64, Rb: F64, h: F64) -> tuple[F64, F64]:
    """Nearest hit t of rays ``t * rd`` from the origin on the box (centre c, axes Rb, half sizes h); normals."""
    o = -(Rb.T @ c)  # the ray origin in the box frame
    d = rd @ Rb  # ray directions in the box frame (n, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-h - o) / d
        t2 = (h - o) / d
    lo = np.where(np.abs(d) > 1e-12, np.minimum(t1, t2), np.where(np.abs(o) <= h, -np.inf, np.inf))
    hi = np.where(np.abs(d) > 1e-12, np.maximum(t1, t2), np.where(np.abs(o) <= h, np.inf, -np.inf))
    t_near = lo.max(axis=1)
    t_far = hi.min(axis=1)
    hit = (t_near <= t_far) & (t_near > 0)
    ax = np.argmax(lo, axis=1)
    sgn = -np.sign(d[np.arange(d.shape[0]), ax])
    nrm = Rb[:, ax].T * sgn[:, None]
    return np.where(hit, t_near, np.inf), nrm


try:  # fast path of the renderer
    import numba as _numba
except ModuleNotFoundError:  # pragma: no cover
    _numba = None  # type: ignore[assignment]


def _render_roi_numpy(rays: F64, ends: list[tuple[F64, F64, float]], labels: NDArray[np.int64],
                      boxes: list[tuple[F64, F64, F64]], box_labels: NDArray[np.int64],
                      depth: F64, label: NDArray[np.int8], shade: F64) -> None:
    """Z-buffer capsules and boxes into ``depth``/``label``/``shade`` (h, w) for rays (h, w, 3) in place."""
    rd = rays.reshape(-1, 3)
    d = depth.reshape(-1)
    lab_f = label.reshape(-1)
    sh = shade.reshape(-1)
    rdn = rd / np.linalg.norm(rd, axis=1, keepdims=True)
    hits = [(_ray_capsule(rd, a_c, b_c, r), lab) for (a_c, b_c, r), lab in zip(ends, labels, strict=True)]
    hits += [(_ray_box(rd, c, Rb, h), lab) for (c, Rb, h), lab in zip(boxes, box_labels, strict=True)]
    for (t, nrm), lab in hits:
        closer = t < np.where(d > 0, d, np.inf)
        d[closer] = t[closer]
        lab_f[closer] = lab
        sh[closer] = 0.35 + 0.65 * np.abs(np.einsum("ij,ij->i", nrm[closer], rdn[closer]))


def _render_roi_py(rays, A, B, R, L, BOX, PB, RB, HB, LB, BBOX, depth, label, shade):
    """numba kernel: same as :func:`_render_roi_numpy`, pixel by pixel.

    A, B (C, 3) capsule ends, R (C,) radii, L (C,) labels, BOX (C, 4) pixel boxes (u0, u1, v0, v1) in
    ROI coordinates outside which capsule c cannot be hit; PB (K, 3) box centres, RB (K, 3, 3) box axes,
    HB (K, 3) half sizes, LB (K,) labels, BBOX (K, 4) their pixel boxes (all in the camera frame).
    """
    h, w = depth.shape
    for i in range(h):
        for j in range(w):
            rx, ry, rz = rays[i, j, 0], rays[i, j, 1], rays[i, j, 2]
            rdrd = rx * rx + ry * ry + rz * rz
            best = depth[i, j] if depth[i, j] > 0 else np.inf
            hit = -1
            nx = ny = nz = 0.0
            for c in range(A.shape[0]):
                if j < BOX[c, 0] or j >= BOX[c, 1] or i < BOX[c, 2] or i >= BOX[c, 3]:
                    continue
                ax, ay, az = A[c, 0], A[c, 1], A[c, 2]
                bax, bay, baz = B[c, 0] - ax, B[c, 1] - ay, B[c, 2] - az
                r = R[c]
                oax, oay, oaz = -ax, -ay, -az
                baba = bax * bax + bay * bay + baz * baz
                t_c = np.inf
                cx = cy = cz = 0.0
                if baba > 1e-12:
                    bard = bax * rx + bay * ry + baz * rz
                    baoa = bax * oax + bay * oay + baz * oaz
                    rdoa = rx * oax + ry * oay + rz * oaz
                    oaoa = oax * oax + oay * oay + oaz * oaz
                    qa = baba * rdrd - bard * bard
                    qb = baba * rdoa - baoa * bard
                    qc = baba * oaoa - baoa * baoa - r * r * baba
                    hh = qb * qb - qa * qc
                    if hh >= 0 and qa > 1e-15:
                        tc = (-qb - np.sqrt(hh)) / qa
                        y = baoa + tc * bard
                        if 0 < y < baba and tc > 0:
                            t_c = tc
                            f = y / baba
                            cx, cy, cz = ax + f * bax, ay + f * bay, az + f * baz
                n_end = 2 if baba > 1e-12 else 1
                for e in range(n_end):
                    ex = ax if e == 0 else B[c, 0]
                    ey = ay if e == 0 else B[c, 1]
                    ez = az if e == 0 else B[c, 2]
                    qb = -(rx * ex + ry * ey + rz * ez)
                    qc = ex * ex + ey * ey + ez * ez - r * r
                    hh = qb * qb - rdrd * qc
                    if hh >= 0:
                        ts = (-qb - np.sqrt(hh)) / rdrd
                        if 0 < ts < t_c:
                            t_c = ts
                            cx, cy, cz = ex, ey, ez
                if t_c < best:
                    best = t_c
                    hit = L[c]
                    nx, ny, nz = (t_c * rx - cx) / r, (t_c * ry - cy) / r, (t_c * rz - cz) / r
            for k in range(PB.shape[0]):
                if j < BBOX[k, 0] or j >= BBOX[k, 1] or i < BBOX[k, 2] or i >= BBOX[k, 3]:
                    continue
                # slab test in the box frame: origin o = -RB^T p, direction d = RB^T ray
                t_near = -np.inf
                t_far = np.inf
                near_axis = 0
                near_sign = 1.0
                miss = False
                for m in range(3):
                    o_m = -(RB[k, 0, m] * PB[k, 0] + RB[k, 1, m] * PB[k, 1] + RB[k, 2, m] * PB[k, 2])
                    d_m = RB[k, 0, m] * rx + RB[k, 1, m] * ry + RB[k, 2, m] * rz
                    hm = HB[k, m]
                    if abs(d_m) <= 1e-12:
                        if abs(o_m) > hm:
                            miss = True
                        continue
                    t1 = (-hm - o_m) / d_m
                    t2 = (hm - o_m) / d_m
                    lo = min(t1, t2)
                    if lo > t_near:
                        t_near = lo
                        near_axis = m
                        near_sign = -1.0 if d_m > 0 else 1.0
                    t_far = min(t_far, max(t1, t2))
                if miss or t_near > t_far or t_near <= 0 or t_near >= best:
                    continue
                best = t_near
                hit = LB[k]
                nx = near_sign * RB[k, 0, near_axis]
                ny = near_sign * RB[k, 1, near_axis]
                nz = near_sign * RB[k, 2, near_axis]
            if hit >= 0:
                depth[i, j] = best
                label[i, j] = hit
                shade[i, j] = 0.35 + 0.65 * abs(nx * rx + ny * ry + nz * rz) / np.sqrt(rdrd)


_render_roi_fast = _numba.njit(cache=True, nogil=True)(_render_roi_py) if _numba is not None else None


class TopViewRenderer:
    """Analytic RGB-D renderer of capsule-and-box bodies for the head-mounted top-view camera.

    Args:
        camera: camera configuration.
        floor_z_m: floor height in the robot frame [m] (rendered as a grey plane).
        fast: use the numba kernel (same result as the numpy path, which is the fallback).
    """

    def __init__(self, camera: TopViewCameraConfig | None = None, floor_z_m: float = -0.93,
                 fast: bool = True) -> None:
        self.camera = camera or TopViewCameraConfig()
        self.fast = fast
        self.K = self.camera.K()
        self.T_robot_camera = self.camera.T_robot_camera()
        self.floor_z_m = floor_z_m
        W, H = self.camera.width, self.camera.height
        v, u = np.mgrid[0:H, 0:W]
        # unnormalised ray directions in the optical frame with z = 1, so the hit parameter t is the depth
        self._rays = np.stack([(u - self.K[0, 2]) / self.K[0, 0], (v - self.K[1, 2]) / self.K[1, 1],
                               np.ones((H, W))], axis=-1)
        self._colours = np.array([*PART_COLOURS_RGB, HEAD_COLOUR_RGB], dtype=float)
        # the floor plane z_robot = floor_z_m is the same in every frame
        Rrc, prc = self.T_robot_camera[:3, :3], self.T_robot_camera[:3, 3]
        dz = self._rays @ Rrc[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_floor = (floor_z_m - prc[2]) / dz
        self._floor_depth = np.where((dz < 0) & (t_floor > 0), t_floor, 0.0).astype(np.float32)
        self._floor_rgb = np.array(FLOOR_COLOUR_RGB, dtype=float) * 0.9

    def _pixel_box(self, pts: F64, margin_m: float) -> tuple[int, int, int, int] | None:
        """Pixel bounding box (u0, u1, v0, v1) of points (k, 3) (camera frame) grown by ``margin_m``."""
        if np.any(pts[:, 2] - margin_m <= 0.02):
            return 0, self.camera.width, 0, self.camera.height
        z = np.concatenate([pts[:, 2] - margin_m, pts[:, 2] + margin_m])
        x = np.concatenate([pts[:, 0], pts[:, 0]])
        y = np.concatenate([pts[:, 1], pts[:, 1]])
        u = np.concatenate([(x - margin_m) / z, (x + margin_m) / z]) * self.K[0, 0] + self.K[0, 2]
        v = np.concatenate([(y - margin_m) / z, (y + margin_m) / z]) * self.K[1, 1] + self.K[1, 2]
        u0, u1 = max(0, int(np.floor(u.min())) - 1), min(self.camera.width, int(np.ceil(u.max())) + 2)
        v0, v1 = max(0, int(np.floor(v.min())) - 1), min(self.camera.height, int(np.ceil(v.max())) + 2)
        if u0 >= u1 or v0 >= v1:
            return None
        return u0, u1, v0, v1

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
        T_cr = np.linalg.inv(self.T_robot_camera)
        R, t0 = T_cr[:3, :3], T_cr[:3, 3]
        g = geometry
        ends = [(R @ g.a[index, c] + t0, R @ g.b[index, c] + t0, float(g.radius_m[c]))
                for c in range(g.radius_m.shape[0])]
        boxes = [(R @ g.box_p_m[index, k] + t0, R @ g.box_R[index, k], np.asarray(g.box_half_m[k], dtype=float))
                 for k in range(g.box_half_m.shape[0])]
        cap_px = [self._pixel_box(np.array([a, b]), r) for a, b, r in ends]
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        box_px = [self._pixel_box(c + (corners * h) @ Rb.T, 0.0) for c, Rb, h in boxes]
        keep_c = [i for i, bx in enumerate(cap_px) if bx is not None]
        keep_b = [i for i, bx in enumerate(box_px) if bx is not None]
        live = [bx for bx in (*cap_px, *box_px) if bx is not None]
        depth = self._floor_depth.copy()
        label = np.full((H, W), BACKGROUND_LABEL, dtype=np.int8)
        rgb = np.broadcast_to(np.rint(self._floor_rgb).astype(np.uint8), (H, W, 3)).copy()
        if not live:
            return Frame(rgb, depth, label)
        # work only inside the union of the primitives' boxes; outside it the floor image is constant
        U0, U1 = min(b[0] for b in live), max(b[1] for b in live)
        V0, V1 = min(b[2] for b in live), max(b[3] for b in live)
        d_roi = depth[V0:V1, U0:U1].astype(np.float64)
        l_roi = label[V0:V1, U0:U1].copy()
        s_roi = np.ones(d_roi.shape)  # floor pixels keep the floor colour
        rays = self._rays[V0:V1, U0:U1]
        off = np.array([U0, U0, V0, V0])
        if self.fast and _render_roi_fast is not None:
            A = np.array([ends[i][0] for i in keep_c]).reshape(-1, 3)
            B = np.array([ends[i][1] for i in keep_c]).reshape(-1, 3)
            CB = np.array([cap_px[i] for i in keep_c], dtype=np.int64).reshape(-1, 4) - off
            PB = np.array([boxes[i][0] for i in keep_b]).reshape(-1, 3)
            RB = np.array([boxes[i][1] for i in keep_b]).reshape(-1, 3, 3)
            HB = np.array([boxes[i][2] for i in keep_b]).reshape(-1, 3)
            BB = np.array([box_px[i] for i in keep_b], dtype=np.int64).reshape(-1, 4) - off
            _render_roi_fast(rays, A, B, np.array([ends[i][2] for i in keep_c], dtype=float), g.label[keep_c], CB,
                             PB, RB, HB, g.box_label[keep_b], BB, d_roi, l_roi, s_roi)
        else:
            _render_roi_numpy(rays, [ends[i] for i in keep_c], g.label[keep_c], [boxes[i] for i in keep_b],
                              g.box_label[keep_b], d_roi, l_roi, s_roi)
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
        depth[V0:V1, U0:U1] = d_roi
        label[V0:V1, U0:U1] = l_roi
        rgb[V0:V1, U0:U1] = np.clip(c_roi, 0, 255).astype(np.uint8)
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


# ------------------------------------------------------------------------------------------------
# movements
MOTIONS = ("A", "B", "C", "D")


def hands_in_view(body: UpperBody, q: ArrayLike, camera: TopViewCameraConfig) -> NDArray[np.bool_]:
    """(n,) both hand centres of ``body`` at joint vectors q (n, n_joints) project into the camera image."""
    centres = body.part_centres(q)[:, [PARTS.index("l_hand"), PARTS.index("r_hand")]]
    T = np.linalg.inv(camera.T_robot_camera())
    p = centres @ T[:3, :3].T + T[:3, 3]
    K = camera.K()
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * p[..., 0] / p[..., 2] + K[0, 2]
        v = K[1, 1] * p[..., 1] / p[..., 2] + K[1, 2]
    ok = (p[..., 2] > 0.1) & (u >= 0) & (u <= camera.width - 1) & (v >= 0) & (v <= camera.height - 1)
    out: NDArray[np.bool_] = np.all(ok, axis=-1)
    return out


def random_poses(body: UpperBody, n: int, rng: np.random.Generator,
                 camera: TopViewCameraConfig | None = None) -> F64:
    """``n`` random training poses (n, n_joints) (§IV-A random movements).

    Uniform in the body's (narrowed) joint ranges, keeping poses with no arm inside the trunk
    (``UpperBody.arm_in_trunk``) and, if ``camera`` is given, both hands in its image ("a user is
    allowed to move both arms freely within the working range of the camera", §III-A).
    """
    out: list[F64] = []
    got = 0
    while got < n:
        Q = body.sample_q(rng, max(64, 2 * (n - got)))
        ok = ~np.asarray(body.arm_in_trunk(Q), dtype=bool)
        if camera is not None:
            ok &= hands_in_view(body, Q, camera)
        out.append(Q[ok])
        got += int(ok.sum())
    return np.concatenate(out)[:n]


def motion_angles(motion: str, n: int, rng: np.random.Generator) -> F64:
    """Four arm angles (n, 4) (elevation, horizontal, rotation, elbow) [rad] of one test motion of §IV-A.

    Two cycles with a random phase.  Amplitudes keep the hands mostly inside the head camera's view
    ("within the working range of the camera", §III-A): elbows bent, arms in front of the body.

    A: arms move left-right (horizontal angle sweeps);
    B: forward-backward (elbow flexion / reach in front);
    C: up-down (elevation sweeps);
    D: vertical circles (elevation and horizontal angle in quadrature).
    """
    if motion not in MOTIONS:
        raise InputError(f"motion: {motion!r} is not one of {', '.join(MOTIONS)}")
    phase = rng.uniform(0, 2 * math.pi)
    s = np.linspace(0.0, 4 * math.pi, n) + phase
    deg = np.radians
    arm = np.zeros((n, 4))
    if motion == "A":
        arm[:, 0] = deg(60)
        arm[:, 1] = deg(15) + deg(35) * np.sin(s)
        arm[:, 3] = deg(60)
    elif motion == "B":
        arm[:, 0] = deg(50) + deg(10) * np.sin(s)
        arm[:, 1] = deg(20)
        arm[:, 3] = deg(70) + deg(40) * np.sin(s)
    elif motion == "C":
        arm[:, 0] = deg(60) + deg(35) * np.sin(s)
        arm[:, 1] = deg(25)
        arm[:, 3] = deg(50)
    else:
        arm[:, 0] = deg(60) + deg(20) * np.sin(s)
        arm[:, 1] = deg(20) + deg(20) * np.cos(s)
        arm[:, 3] = deg(50)
    return arm


def motion_poses(motion: str, n: int, body: UpperBody, rng: np.random.Generator,
                 jitter_deg: float = 2.0) -> F64:
    """Joint vectors (n, n_joints) of one test motion (:func:`motion_angles`, both arms alike).

    The angles are mapped to the body's joints, every joint gets a small per-frame jitter
    (``jitter_deg``, so the repetitions differ) and the result is clipped to the body's ranges (a
    limited right arm stops at its limits).
    """
    arm = motion_angles(motion, n, rng)
    q = body.q_from_arm_angles(arm, arm) + rng.normal(0.0, math.radians(jitter_deg), (n, body.n_joints))
    return body.clip_q(q)


@dataclass(frozen=True)
class DatasetConfig:
    """What one data set holds.

    Attributes:
        n_frames: number of frames.
        motion: "random" (training) or one of "A"-"D".
        right_limitation: right-arm limitation level in [0, 1] (§IV-A: the user pretends a limited right arm).
        body_sizes: body sizes drawn uniformly per frame (``dressbot.humans`` presets, ``BODY_SIZE_NAMES``).
        seed: master seed.
        camera: the top-view camera.
        placement: where the user sits.
    """

    n_frames: int = 100
    motion: str = "random"
    right_limitation: float = 0.0
    body_sizes: tuple[str, ...] = BODY_SIZE_NAMES
    seed: int = 0
    camera: TopViewCameraConfig = field(default_factory=TopViewCameraConfig)
    placement: UserPlacement = field(default_factory=UserPlacement)


class FrameMeta(NamedTuple):
    """Ground truth of one generated frame: joint vector (n_joints,) [rad] of the ``UpperBody``, body size
    name, part centres (8, 3) [m] (``UpperBody.part_centres``, robot frame)."""

    q: F64
    body_size: str
    part_centres_m: F64


def generate_frames(cfg: DatasetConfig, noise: bool = True) -> Iterator[tuple[Frame, FrameMeta]]:
    """Yield ``(Frame, FrameMeta)`` for each frame of the data set, deterministically from ``cfg.seed``.

    A frame sequence of one motion uses one body size (one person per recording); random training frames
    draw a body size per frame.
    """
    if cfg.motion != "random" and cfg.motion not in MOTIONS:
        raise InputError(f"motion: {cfg.motion!r} is not 'random' or one of {', '.join(MOTIONS)}")
    for b in cfg.body_sizes:
        if b not in BODY_SIZES:
            raise InputError(f"body_sizes: {b!r} is not one of {', '.join(BODY_SIZES)}")
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 3]))
    noise_rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 4]))
    bodies = {name: topview_user(name, cfg.right_limitation, cfg.placement) for name in cfg.body_sizes}
    if cfg.motion == "random":
        sizes = [cfg.body_sizes[i] for i in rng.integers(0, len(cfg.body_sizes), cfg.n_frames)]
        q_all: list[F64] = [np.zeros(0)] * cfg.n_frames
        for name in cfg.body_sizes:  # poses per size, in a fixed order
            idx = [i for i, s in enumerate(sizes) if s == name]
            if idx:
                for i, q in zip(idx, random_poses(bodies[name], len(idx), rng, cfg.camera), strict=True):
                    q_all[i] = q
    else:
        sizes = [cfg.body_sizes[int(rng.integers(0, len(cfg.body_sizes)))]] * cfg.n_frames
        q_all = list(motion_poses(cfg.motion, cfg.n_frames, bodies[sizes[0]], rng))
    renderer = TopViewRenderer(cfg.camera, floor_z_m=cfg.placement.floor_z_m)
    for i in range(cfg.n_frames):
        body = bodies[sizes[i]]
        q = q_all[i][None]
        frame = renderer.render(body_geometry(body, q), 0, noise_rng, noise=noise)
        yield frame, FrameMeta(q_all[i].copy(), sizes[i], body.part_centres(q)[0])

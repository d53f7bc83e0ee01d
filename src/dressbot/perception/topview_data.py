"""Top-view RGB-D frames of a user moving their arms (seed 003, §III-A and §IV-A).

A Baxter head camera (640x480, Xtion-like: 45 deg vertical field of view) looks down at a standing user
whose upper-body clothing has eight colours (L/R shoulder, upper arm, forearm, hand).  The user is a set
of capsules (a stand-in for ``dressbot.humans``' upper body until it lands) posed by four angles per arm.

Frames are rendered by an analytic z-buffer: every pixel ray is intersected with every capsule (and the
floor plane) in closed form, inside each capsule's projected bounding box.  This gives exactly what a
pinhole RGB-D camera sees of the capsule body, at ~ms per frame instead of ~20 ms for a MuJoCo render;
``tests/jacket/test_topview_mujoco.py`` checks it against MuJoCo's depth render of the same pose.

Arm angles (per arm, [rad]): ``elevation`` of the upper arm from hanging down (0) towards horizontal
(pi/2) and above; ``horizontal`` angle of the arm's plane from straight forward (0) towards the arm's own
side (positive = outwards); ``rotation`` of the humerus about its own axis; ``elbow`` flexion (0 = straight).
Order in a pose vector ``q`` (8,): right (elevation, horizontal, rotation, elbow), then left.

Frames: the robot (base) frame is x forward, y left, z up; the user stands with their back to the robot,
facing +x, so the user's left is the robot's left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_in_range
from dressbot.core.errors import InputError
from dressbot.core.transforms import rot_y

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

JOINTS_PER_ARM = ("elevation", "horizontal", "rotation", "elbow")


@dataclass(frozen=True)
class BodySize:
    """Anthropometry of the capsule upper body (adult medians scaled by ``scale``).

    Attributes:
        scale: overall size factor [-] (1.0: ~50th percentile adult).
        shoulder_height_m: height of the shoulder joints above the floor at scale 1 [m] (seated user).
        shoulder_half_width_m: neck-to-shoulder-joint distance [m].
        upper_arm_m, forearm_m, hand_m: segment lengths [m].
        upper_arm_radius_m, forearm_radius_m, hand_radius_m, shoulder_radius_m: capsule radii [m].
        trunk_radius_m: radius of each (left/right) trunk capsule [m].
        head_radius_m: head sphere radius [m]; head_height_m: head centre above the shoulder line [m].
    """

    scale: float = 1.0
    shoulder_height_m: float = 1.05
    shoulder_half_width_m: float = 0.19
    upper_arm_m: float = 0.29
    forearm_m: float = 0.26
    hand_m: float = 0.17
    shoulder_radius_m: float = 0.055
    upper_arm_radius_m: float = 0.048
    forearm_radius_m: float = 0.038
    hand_radius_m: float = 0.032
    trunk_radius_m: float = 0.08
    head_radius_m: float = 0.095
    head_height_m: float = 0.24

    def validate(self) -> None:
        check_in_range(self.scale, "BodySize.scale", 0.5, 1.5)


#: the body sizes used by the data sets (small, medium, large)
BODY_SIZES: dict[str, BodySize] = {"small": BodySize(scale=0.9), "medium": BodySize(), "large": BodySize(scale=1.1)}


@dataclass(frozen=True)
class ArmRanges:
    """Joint ranges of both arms [rad]: arrays (4, 2) of (low, high) per joint, right arm then left.

    Defaults are healthy active ranges (elevation 0-150 deg, horizontal -30-110 deg, humeral rotation
    -60-80 deg, elbow 0-140 deg), restricted to what a top-view camera sees of a standing user.
    """

    right: tuple[tuple[float, float], ...] = (
        (0.0, math.radians(150)), (math.radians(-30), math.radians(110)),
        (math.radians(-60), math.radians(80)), (0.0, math.radians(140)),
    )
    left: tuple[tuple[float, float], ...] = (
        (0.0, math.radians(150)), (math.radians(-30), math.radians(110)),
        (math.radians(-60), math.radians(80)), (0.0, math.radians(140)),
    )

    def array(self) -> F64:
        """(8, 2) ranges in pose-vector order."""
        return np.array([*self.right, *self.left], dtype=float)

    def with_right_limitation(self, level: float) -> ArmRanges:
        """Narrow the right arm's ranges: ``level`` 0 = healthy, 1 = elevation <= 45 deg, elbow <= 70 deg.

        The upper bounds of elevation, horizontal angle and elbow flexion shrink linearly with ``level``
        towards (45, 40, 70) deg; lower bounds stay.
        """
        lv = check_in_range(level, "level", 0.0, 1.0)
        lim_hi = np.radians([45.0, 40.0, 80.0, 70.0])
        r = np.array(self.right, dtype=float)
        r[:, 1] = r[:, 1] + lv * (np.minimum(lim_hi, r[:, 1]) - r[:, 1])
        return replace(self, right=tuple((float(a), float(b)) for a, b in r))

    def clip(self, q: F64) -> F64:
        rng = self.array()
        out: F64 = np.clip(q, rng[:, 0], rng[:, 1])
        return out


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
    """Where the user stands in the robot frame.

    Attributes:
        neck_xy_m: horizontal position of the point between the shoulders [m].
        floor_z_m: floor height in the robot frame [m] (Baxter's base is 0.93 m above the floor).
    """

    neck_xy_m: tuple[float, float] = (0.55, 0.0)
    floor_z_m: float = -0.93


class Capsules(NamedTuple):
    """A batch of capsule bodies.

    Attributes:
        a, b: (n, C, 3) segment end points in the robot frame [m].
        radius_m: (C,) radii [m].
        label: (C,) part label (0-7), or ``HEAD_LABEL``.
    """

    a: F64
    b: F64
    radius_m: F64
    label: NDArray[np.int64]


def _arm_frames(q_arm: F64, side_sign: float) -> tuple[F64, F64]:
    """Upper-arm and forearm unit directions (n, 3) for arm angles (n, 4); side_sign -1 right, +1 left."""
    e, h, r, el = q_arm[:, 0], q_arm[:, 1], q_arm[:, 2], q_arm[:, 3]
    # upper arm: elevation in the forward plane, then turned outwards by the horizontal angle
    d_up = np.stack([np.sin(e) * np.cos(h), side_sign * np.sin(e) * np.sin(h), -np.cos(e)], axis=1)
    # forearm: elbow flexion in the plane spanned by the upper arm and a "forward" normal rotated by r
    fwd = np.stack([np.cos(e) * np.cos(h), side_sign * np.cos(e) * np.sin(h), np.sin(e)], axis=1)
    lat = np.cross(d_up, fwd)
    n_flex = np.cos(r)[:, None] * fwd + np.sin(r)[:, None] * lat * side_sign
    d_fore = np.cos(el)[:, None] * d_up + np.sin(el)[:, None] * n_flex
    return d_up, d_fore


class UpperBody:
    """Capsule upper body: pose vectors -> capsules, part reference points, hand positions.

    Args:
        size: anthropometry.
        placement: where the user stands.
    """

    def __init__(self, size: BodySize | None = None, placement: UserPlacement | None = None) -> None:
        self.size = size or BodySize()
        self.size.validate()
        self.placement = placement or UserPlacement()

    def _len(self, value: float) -> float:
        return value * self.size.scale

    @property
    def p_robot_neck(self) -> F64:
        """(3,) point between the shoulders [m]."""
        s = self.size
        x, y = self.placement.neck_xy_m
        return np.array([x, y, self.placement.floor_z_m + s.shoulder_height_m * s.scale])

    def shoulders(self) -> tuple[F64, F64]:
        """(3,) right and left shoulder joint positions [m]."""
        w = self._len(self.size.shoulder_half_width_m)
        n = self.p_robot_neck
        return n + [0.0, -w, 0.0], n + [0.0, w, 0.0]

    def joint_positions(self, q: ArrayLike) -> dict[str, F64]:
        """Shoulder, elbow, wrist and hand-tip positions per arm, each (n, 3) [m], for poses (n, 8)."""
        Q = check_array(q, "q", shape=(None, 8))
        out: dict[str, F64] = {}
        for side, sign, cols in (("r", -1.0, slice(0, 4)), ("l", 1.0, slice(4, 8))):
            sh = self.shoulders()[0 if side == "r" else 1]
            d_up, d_fore = _arm_frames(Q[:, cols], sign)
            elbow = sh + self._len(self.size.upper_arm_m) * d_up
            wrist = elbow + self._len(self.size.forearm_m) * d_fore
            tip = wrist + self._len(self.size.hand_m) * d_fore
            out[f"{side}_shoulder"] = np.broadcast_to(sh, elbow.shape).copy()
            out[f"{side}_elbow"], out[f"{side}_wrist"], out[f"{side}_hand_tip"] = elbow, wrist, tip
        return out

    def part_centres(self, q: ArrayLike) -> F64:
        """(n, 8, 3) axis midpoint of each part's capsule (shoulder: the shoulder joint) [m]."""
        j = self.joint_positions(q)
        cols = []
        for part in PARTS:
            side, name = part[0], part[2:]
            if name == "shoulder":
                cols.append(j[f"{side}_shoulder"])
            elif name == "upper_arm":
                cols.append(0.5 * (j[f"{side}_shoulder"] + j[f"{side}_elbow"]))
            elif name == "forearm":
                cols.append(0.5 * (j[f"{side}_elbow"] + j[f"{side}_wrist"]))
            else:
                cols.append(0.5 * (j[f"{side}_wrist"] + j[f"{side}_hand_tip"]))
        return np.stack(cols, axis=1)

    def capsules(self, q: ArrayLike) -> Capsules:
        """Capsules of the body for poses (n, 8)."""
        Q = check_array(q, "q", shape=(None, 8))
        n = Q.shape[0]
        s, L = self.size, self._len
        j = self.joint_positions(Q)
        neck = np.broadcast_to(self.p_robot_neck, (n, 3))
        a_list, b_list, rad, lab = [], [], [], []

        def add(a: F64, b: F64, r: float, label: int) -> None:
            a_list.append(np.broadcast_to(a, (n, 3)))
            b_list.append(np.broadcast_to(b, (n, 3)))
            rad.append(r)
            lab.append(label)

        for side, lbl in (("l", 0), ("r", 1)):
            sign = 1.0 if side == "l" else -1.0
            # shoulder girdle from near the neck to the shoulder joint, and one trunk half below it
            add(neck + [0.0, sign * L(0.04), 0.0], j[f"{side}_shoulder"], L(s.shoulder_radius_m), lbl)
            top = neck + [-L(0.01), sign * L(0.08), -L(0.08)]
            add(top, top + [0.0, 0.0, -L(0.30)], L(s.trunk_radius_m), lbl)
            add(j[f"{side}_shoulder"], j[f"{side}_elbow"], L(s.upper_arm_radius_m), lbl + 2)
            add(j[f"{side}_elbow"], j[f"{side}_wrist"], L(s.forearm_radius_m), lbl + 4)
            add(j[f"{side}_wrist"], j[f"{side}_hand_tip"], L(s.hand_radius_m), lbl + 6)
        head = neck + [0.0, 0.0, L(s.head_height_m)]
        add(neck + [0.0, 0.0, L(0.05)], head, L(0.05), HEAD_LABEL)  # neck
        add(head, head, L(s.head_radius_m), HEAD_LABEL)
        return Capsules(np.stack(a_list, axis=1), np.stack(b_list, axis=1), np.array(rad),
                        np.array(lab, dtype=np.int64))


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


try:  # fast path of the renderer
    import numba as _numba
except ModuleNotFoundError:  # pragma: no cover
    _numba = None  # type: ignore[assignment]


def _render_roi_numpy(rays: F64, ends: list[tuple[F64, F64, float]], labels: NDArray[np.int64],
                      depth: F64, label: NDArray[np.int8], shade: F64) -> None:
    """Z-buffer the capsules into ``depth``/``label``/``shade`` (h, w) for rays (h, w, 3) in place."""
    rd = rays.reshape(-1, 3)
    d = depth.reshape(-1)
    lab_f = label.reshape(-1)
    sh = shade.reshape(-1)
    rdn = rd / np.linalg.norm(rd, axis=1, keepdims=True)
    for (a_c, b_c, r), lab in zip(ends, labels, strict=True):
        t, nrm = _ray_capsule(rd, a_c, b_c, r)
        closer = t < np.where(d > 0, d, np.inf)
        d[closer] = t[closer]
        lab_f[closer] = lab
        sh[closer] = 0.35 + 0.65 * np.abs(np.einsum("ij,ij->i", nrm[closer], rdn[closer]))


def _render_roi_py(rays, A, B, R, L, BOX, depth, label, shade):
    """numba kernel: same as :func:`_render_roi_numpy`, pixel by pixel.

    A, B (C, 3) capsule ends, R (C,) radii, L (C,) labels, BOX (C, 4) pixel boxes (u0, u1, v0, v1) in
    ROI coordinates outside which capsule c cannot be hit.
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
                    hit = c
                    nx, ny, nz = (t_c * rx - cx) / r, (t_c * ry - cy) / r, (t_c * rz - cz) / r
            if hit >= 0:
                depth[i, j] = best
                label[i, j] = L[hit]
                shade[i, j] = 0.35 + 0.65 * abs(nx * rx + ny * ry + nz * rz) / np.sqrt(rdrd)


_render_roi_fast = _numba.njit(cache=True, nogil=True)(_render_roi_py) if _numba is not None else None


class TopViewRenderer:
    """Analytic RGB-D renderer of capsule bodies for the head-mounted top-view camera.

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

    def _bbox(self, a_c: F64, b_c: F64, r: float) -> tuple[int, int, int, int] | None:
        """Pixel bounding box (u0, u1, v0, v1) of a capsule in the optical frame, None if behind."""
        pts = np.array([a_c, b_c])
        if np.any(pts[:, 2] - r <= 0.02):
            return 0, self.camera.width, 0, self.camera.height
        # project the end spheres' bounding boxes conservatively
        zmin = pts[:, 2] - r
        u = np.concatenate([(pts[:, 0] - r) / zmin, (pts[:, 0] + r) / zmin, (pts[:, 0] - r) / (pts[:, 2] + r),
                            (pts[:, 0] + r) / (pts[:, 2] + r)]) * self.K[0, 0] + self.K[0, 2]
        v = np.concatenate([(pts[:, 1] - r) / zmin, (pts[:, 1] + r) / zmin, (pts[:, 1] - r) / (pts[:, 2] + r),
                            (pts[:, 1] + r) / (pts[:, 2] + r)]) * self.K[1, 1] + self.K[1, 2]
        u0, u1 = max(0, int(np.floor(u.min())) - 1), min(self.camera.width, int(np.ceil(u.max())) + 2)
        v0, v1 = max(0, int(np.floor(v.min())) - 1), min(self.camera.height, int(np.ceil(v.max())) + 2)
        if u0 >= u1 or v0 >= v1:
            return None
        return u0, u1, v0, v1

    def render(self, caps: Capsules, index: int = 0, rng: np.random.Generator | None = None,
               noise: bool = True) -> Frame:
        """Render capsule set ``index`` of ``caps``.

        Args:
            caps: capsule batch (robot frame).
            index: which pose of the batch.
            rng: noise generator (required when ``noise`` and the camera has noise).
            noise: add the camera's depth and RGB noise.

        Returns:
            The :class:`Frame`.
        """
        H, W = self.camera.height, self.camera.width
        T_cr = np.linalg.inv(self.T_robot_camera)
        R, t0 = T_cr[:3, :3], T_cr[:3, 3]
        ends = [(R @ caps.a[index, c] + t0, R @ caps.b[index, c] + t0, float(caps.radius_m[c]))
                for c in range(caps.radius_m.shape[0])]
        boxes = [self._bbox(a, b, r) for a, b, r in ends]
        live = [bx for bx in boxes if bx is not None]
        depth = self._floor_depth.copy()
        label = np.full((H, W), BACKGROUND_LABEL, dtype=np.int8)
        rgb = np.broadcast_to(np.rint(self._floor_rgb).astype(np.uint8), (H, W, 3)).copy()
        if not live:
            return Frame(rgb, depth, label)
        # work only inside the union of the capsules' boxes; outside it the floor image is constant
        U0, U1 = min(b[0] for b in live), max(b[1] for b in live)
        V0, V1 = min(b[2] for b in live), max(b[3] for b in live)
        d_roi = depth[V0:V1, U0:U1].astype(np.float64)
        l_roi = label[V0:V1, U0:U1].copy()
        s_roi = np.full(d_roi.shape, 0.9)
        rays = self._rays[V0:V1, U0:U1]
        keep = [i for i, bx in enumerate(boxes) if bx is not None]
        if self.fast and _render_roi_fast is not None:
            A = np.array([ends[i][0] for i in keep])
            B = np.array([ends[i][1] for i in keep])
            BOX = np.array([boxes[i] for i in keep], dtype=np.int64) - np.array([U0, U0, V0, V0])
            _render_roi_fast(rays, A, B, np.array([ends[i][2] for i in keep]), caps.label[keep], BOX,
                             d_roi, l_roi, s_roi)
        else:
            _render_roi_numpy(rays, [ends[i] for i in keep], caps.label[keep], d_roi, l_roi, s_roi)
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


def capsules_mjcf(caps: Capsules, index: int, camera: TopViewCameraConfig) -> str:
    """A stand-alone MJCF scene of capsule set ``index`` and the top-view camera ``"top"`` (robot frame as
    world), for validating :class:`TopViewRenderer` against MuJoCo's renderer."""
    T = camera.T_robot_camera()
    xy = " ".join(map(str, [*T[:3, 0], *(-T[:3, 1])]))  # MuJoCo cameras look along -z with y up
    geoms = []
    for c in range(caps.radius_m.shape[0]):
        a, b, r = caps.a[index, c], caps.b[index, c], caps.radius_m[c]
        if np.linalg.norm(b - a) < 1e-9:
            geoms.append(f'<geom type="sphere" size="{r}" pos="{a[0]} {a[1]} {a[2]}"/>')
        else:
            geoms.append(f'<geom type="capsule" size="{r}" fromto="{a[0]} {a[1]} {a[2]} {b[0]} {b[1]} {b[2]}"/>')
    p = T[:3, 3]
    return (f'<mujoco><compiler angle="radian"/><statistic extent="1" center="0.5 0 0"/>'
            f'<visual><map znear="0.02" zfar="20"/><quality offsamples="0"/>'
            f'<global offwidth="{camera.width}" offheight="{camera.height}"/></visual><worldbody>'
            + "".join(geoms)
            + f'<camera name="top" pos="{p[0]} {p[1]} {p[2]}" fovy="{camera.fovy_deg}" xyaxes="{xy}"/>'
            + "</worldbody></mujoco>")


# ------------------------------------------------------------------------------------------------
# movements
MOTIONS = ("A", "B", "C", "D")


def random_poses(n: int, ranges: ArmRanges, rng: np.random.Generator) -> F64:
    """``n`` random training poses (n, 8), each arm uniform within its ranges (§IV-A random movements)."""
    r = ranges.array()
    return r[:, 0] + rng.random((n, 8)) * (r[:, 1] - r[:, 0])


def motion_poses(motion: str, n: int, ranges: ArmRanges, rng: np.random.Generator) -> F64:
    """Poses (n, 8) of one test motion of §IV-A over two cycles, clipped to ``ranges``.

    Amplitudes keep the hands mostly inside the head camera's view ("within the working range of the
    camera", §III-A): elbows bent, arms in front of the body.

    A: arms move left-right (horizontal angle sweeps);
    B: forward-backward (elbow flexion / reach in front);
    C: up-down (elevation sweeps);
    D: vertical circles (elevation and horizontal angle in quadrature).
    A small per-frame jitter (2 deg) and a random phase make the repetitions differ.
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
    q = np.concatenate([arm, arm], axis=1) + rng.normal(0.0, deg(2.0), (n, 8))
    return ranges.clip(q)


@dataclass(frozen=True)
class DatasetConfig:
    """What one data set holds.

    Attributes:
        n_frames: number of frames.
        motion: "random" (training) or one of "A"-"D".
        right_limitation: right-arm limitation level in [0, 1] (§IV-A: the user pretends a limited right arm).
        body_sizes: body sizes drawn uniformly per frame (names in ``BODY_SIZES``).
        seed: master seed.
    """

    n_frames: int = 100
    motion: str = "random"
    right_limitation: float = 0.0
    body_sizes: tuple[str, ...] = ("small", "medium", "large")
    seed: int = 0
    camera: TopViewCameraConfig = field(default_factory=TopViewCameraConfig)


class FrameMeta(NamedTuple):
    """Ground truth of one generated frame: pose (8,) [rad], body size name, part centres (8, 3) [m]."""

    q: F64
    body_size: str
    part_centres_m: F64


def generate_frames(cfg: DatasetConfig, noise: bool = True):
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
    ranges = ArmRanges().with_right_limitation(cfg.right_limitation)
    if cfg.motion == "random":
        q_all = random_poses(cfg.n_frames, ranges, rng)
        sizes = [cfg.body_sizes[i] for i in rng.integers(0, len(cfg.body_sizes), cfg.n_frames)]
    else:
        q_all = motion_poses(cfg.motion, cfg.n_frames, ranges, rng)
        sizes = [cfg.body_sizes[int(rng.integers(0, len(cfg.body_sizes)))]] * cfg.n_frames
    renderer = TopViewRenderer(cfg.camera)
    bodies = {name: UpperBody(BODY_SIZES[name]) for name in set(sizes)}
    for i in range(cfg.n_frames):
        body = bodies[sizes[i]]
        q = q_all[i : i + 1]
        frame = renderer.render(body.capsules(q), 0, noise_rng, noise=noise)
        yield frame, FrameMeta(q_all[i].copy(), sizes[i], body.part_centres(q)[0])

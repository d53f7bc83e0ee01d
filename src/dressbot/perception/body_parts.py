"""Upper-body parts from top-view RGB-D frames (seed 003, §III-A).

* :func:`extract_foreground` removes the background (everything near the floor or outside the
  workspace box) and the head (a vertical cylinder over the neck, calibrated once per user with
  :func:`estimate_head_axis` because the torso does not move), returning the filtered depth image;
* :class:`ColourLabeller` turns the RGB image of the eight-colour clothing into per-pixel training
  labels: L*a*b* sample colours per cloth, the nearest-neighbour rule (tabulated once on a 64^3 RGB
  grid, so labelling a frame is a table look-up), then erosion and dilation per label (an opening) to
  remove light noise; pixels that do not survive are unlabelled (-1);
* :func:`extract_joints` takes per-pixel part labels (from the forest or the colours), filters outliers
  per part, averages the 2-D pixel coordinates, gives them depth and converts them to 3-D in the
  camera frame and then the robot frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError, PerceptionError
from dressbot.perception.part_labels import HEAD_COLOUR_RGB, N_PARTS, PART_COLOURS_RGB

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

__all__ = [
    "ColourLabeller",
    "ForegroundConfig",
    "HeadAxis",
    "JointEstimate",
    "UpperBodyPoseEstimator",
    "estimate_head_axis",
    "extract_foreground",
    "extract_joints",
    "points_robot",
    "sample_training_pixels",
]


_RAY_CACHE: dict[bytes, tuple[NDArray[np.float32], NDArray[np.float32]]] = {}


def _robot_rays(shape: tuple[int, int], K: F64, T_robot_camera: F64) -> tuple[NDArray[np.float32],
                                                                             NDArray[np.float32]]:
    """Per-pixel ray directions (H, W, 3) in the robot frame (scaled so that depth multiplies them)."""
    key = np.asarray(shape).tobytes() + np.asarray(K).tobytes() + np.asarray(T_robot_camera).tobytes()
    hit = _RAY_CACHE.get(key)
    if hit is None:
        h, w = shape
        v, u = np.mgrid[0:h, 0:w]
        rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((h, w))], axis=-1)
        hit = ((rays @ T_robot_camera[:3, :3].T).astype(np.float32), T_robot_camera[:3, 3].astype(np.float32))
        if len(_RAY_CACHE) > 8:
            _RAY_CACHE.clear()
        _RAY_CACHE[key] = hit
    return hit


_AXES_CACHE: dict[bytes, tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]] = {}


def _robot_ray_axes(shape: tuple[int, int], K: F64, T_robot_camera: F64) -> tuple[
        tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]], NDArray[np.float32]]:
    """The x, y, z components of :func:`_robot_rays` as contiguous (H, W) arrays, and the ray origin."""
    rays, origin = _robot_rays(shape, K, T_robot_camera)
    key = np.asarray(shape).tobytes() + np.asarray(K).tobytes() + np.asarray(T_robot_camera).tobytes()
    hit = _AXES_CACHE.get(key)
    if hit is None:
        hit = (np.ascontiguousarray(rays[..., 0]), np.ascontiguousarray(rays[..., 1]),
               np.ascontiguousarray(rays[..., 2]))
        if len(_AXES_CACHE) > 8:
            _AXES_CACHE.clear()
        _AXES_CACHE[key] = hit
    return hit, origin


def points_robot(depth_m: ArrayLike, K: F64, T_robot_camera: F64) -> NDArray[np.float32]:
    """(H, W, 3) robot-frame points of every pixel [m] (pixels with depth 0 map to the camera centre)."""
    D = np.asarray(depth_m, dtype=np.float32)
    rays, origin = _robot_rays((int(D.shape[0]), int(D.shape[1])), K, T_robot_camera)
    out: NDArray[np.float32] = origin + D[..., None] * rays
    return out


class HeadAxis(NamedTuple):
    """Vertical cylinder containing the head: axis (x, y) [m], radius [m], lower end z [m] (robot frame)."""

    xy_m: tuple[float, float]
    radius_m: float
    z_min_m: float


@dataclass(frozen=True)
class ForegroundConfig:
    """Foreground extraction parameters (robot frame).

    Attributes:
        min_height_above_floor_m: points lower than this above the floor are background [m].
        floor_z_m: floor height [m].
        box_min_m, box_max_m: workspace box of the user [m]; outside is background (x >= 0.32 m keeps
            Baxter's own head and screen, which the head camera sees, out of the foreground).
        head_radius_margin_m: added to the calibrated head radius [m].
    """

    min_height_above_floor_m: float = 0.35
    floor_z_m: float = -0.93
    box_min_m: tuple[float, float, float] = (0.32, -1.2, -0.9)
    box_max_m: tuple[float, float, float] = (1.5, 1.2, 1.0)
    head_radius_margin_m: float = 0.02


def estimate_head_axis(depth_m: ArrayLike, K: F64, T_robot_camera: F64, cfg: ForegroundConfig | None = None,
                       head_radius_m: float = 0.1, neck_drop_m: float = 0.26) -> HeadAxis:
    """Calibrate the head cylinder from one frame with the arms below the head.

    The highest foreground point is on the head; the axis is the mean (x, y) of the points within
    ``head_radius_m`` of it horizontally and within 10 cm below it; the cylinder starts ``neck_drop_m``
    below the top of the head (above the shoulders, below the neck).
    """
    c = cfg or ForegroundConfig()
    P = points_robot(depth_m, K, T_robot_camera)
    D = np.asarray(depth_m)
    fg = (D > 0) & (P[..., 2] > c.floor_z_m + c.min_height_above_floor_m)
    if not np.any(fg):
        raise PerceptionError("estimate_head_axis: no foreground in the calibration frame")
    Q = P[fg]
    top = Q[np.argmax(Q[:, 2])]
    near = Q[(np.linalg.norm(Q[:, :2] - top[:2], axis=1) < head_radius_m) & (Q[:, 2] > top[2] - 0.10)]
    xy = near[:, :2].mean(axis=0)
    return HeadAxis((float(xy[0]), float(xy[1])), head_radius_m, float(top[2] - neck_drop_m))


def extract_foreground(depth_m: ArrayLike, K: F64, T_robot_camera: F64, head: HeadAxis | None,
                       cfg: ForegroundConfig | None = None) -> tuple[NDArray[np.float32], NDArray[np.bool_]]:
    """Filter background and head out of a depth image.

    Args:
        depth_m: (H, W) depth [m] (0 = no return).
        K: (3, 3) intrinsics.
        T_robot_camera: (4, 4) camera pose in the robot frame.
        head: calibrated head cylinder, or None to keep the head.
        cfg: parameters.

    Returns:
        (filtered depth (H, W) float32 with 0 outside the foreground, foreground mask (H, W)).
    """
    c = cfg or ForegroundConfig()
    D = np.asarray(depth_m, dtype=np.float32)
    if D.ndim != 2:
        raise InputError(f"depth_m: expected an (H, W) image, got shape {D.shape}")
    (rx, ry, rz), origin = _robot_ray_axes((int(D.shape[0]), int(D.shape[1])), K, T_robot_camera)
    # the height test on every pixel, the others only on the pixels that pass it, one coordinate at a
    # time (the same float32 arithmetic and float64 comparisons as points_robot and the box test, per pixel)
    idx = np.flatnonzero((D > 0) & (origin[2] + D * rz > c.floor_z_m + c.min_height_above_floor_m))
    d = D.ravel()[idx]
    P = [origin[a] + d * r.ravel()[idx] for a, r in enumerate((rx, ry, rz))]
    keep = np.ones(idx.size, dtype=bool)
    for a in range(3):
        keep &= (P[a] >= np.float64(c.box_min_m[a])) & (P[a] <= np.float64(c.box_max_m[a]))
    if head is not None:
        r = np.hypot(P[0] - head.xy_m[0], P[1] - head.xy_m[1])
        keep &= ~((r < head.radius_m + c.head_radius_margin_m) & (P[2] > head.z_min_m))
    fg = np.zeros(D.shape, dtype=bool)
    fg.ravel()[idx[keep]] = True
    return np.where(fg, D, np.float32(0.0)).astype(np.float32), fg


def _lab(rgb_u8: NDArray[np.uint8]) -> NDArray[np.float32]:
    """CIE L*a*b* (L in [0, 100], a/b ~ [-128, 127]) of sRGB uint8 pixels (..., 3)."""
    flat = np.asarray(rgb_u8, dtype=np.uint8).reshape(-1, 1, 3)
    lab = cv2.cvtColor(flat.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
    out: NDArray[np.float32] = lab.reshape(*np.shape(rgb_u8)[:-1], 3).astype(np.float32)
    return out


class ColourLabeller:
    """Training labels from the eight-colour clothing.

    Args:
        shades: brightness factors at which each cloth colour is sampled (its L*a*b* sample colours).
        kernel_px: side of the square structuring element of the erosion and dilation [px].
        include_head: add the head colour as a ninth class (its pixels are then unlabelled).
    """

    def __init__(self, shades: tuple[float, ...] = (0.4, 0.6, 0.8, 1.0), kernel_px: int = 3,
                 include_head: bool = True) -> None:
        cols = [*PART_COLOURS_RGB, *( [HEAD_COLOUR_RGB] if include_head else [])]
        samples, labels = [], []
        for k, c in enumerate(cols):
            for s in shades:
                samples.append(np.clip(np.array(c) * s, 0, 255))
                labels.append(k)
        self.sample_lab = _lab(np.array(samples, dtype=np.uint8)[None])[0]
        self.sample_label = np.array(labels, dtype=np.int64)
        self.kernel = np.ones((kernel_px, kernel_px), np.uint8)
        # the nearest-neighbour rule tabulated on a 64^3 RGB grid (bins of 4 levels; bin centres)
        g = np.arange(64) * 4 + 1.5
        grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
        lab = _lab(np.rint(grid).astype(np.uint8)[None])[0]
        lut = np.empty(grid.shape[0], dtype=np.int64)
        for a in range(0, grid.shape[0], 32768):
            d2 = ((lab[a : a + 32768, None, :] - self.sample_lab[None]) ** 2).sum(-1)
            lut[a : a + 32768] = self.sample_label[np.argmin(d2, axis=1)]
        self._lut = lut

    def nearest(self, rgb: ArrayLike) -> I64:
        """Nearest sample colour's class of RGB pixels (n, 3), exact in L*a*b* (no tabulation)."""
        lab = _lab(np.asarray(rgb, dtype=np.uint8).reshape(1, -1, 3))[0]
        d2 = ((lab[:, None, :] - self.sample_lab[None]) ** 2).sum(-1)
        out: I64 = self.sample_label[np.argmin(d2, axis=1)]
        return out

    def label(self, rgb: ArrayLike, foreground: ArrayLike) -> NDArray[np.int8]:
        """(H, W) int8 label per pixel: 0-7 parts, -1 background / head / removed by the opening."""
        img = np.asarray(rgb, dtype=np.uint8)
        fg = np.asarray(foreground, dtype=bool)
        if img.shape[:2] != fg.shape or img.ndim != 3:
            raise InputError(f"rgb/foreground: expected (H, W, 3) and (H, W), got {img.shape} and {fg.shape}")
        out = np.full(fg.shape, -1, dtype=np.int8)
        idx = np.flatnonzero(fg)
        if idx.size == 0:
            return out
        px = img.reshape(-1, 3)[idx].astype(np.int64) >> 2
        raw = self._lut[(px[:, 0] << 12) | (px[:, 1] << 6) | px[:, 2]]  # nearest-neighbour rule
        lbl = np.full(fg.size, -1, dtype=np.int64)
        lbl[idx] = np.where(raw < N_PARTS, raw, -1)
        lbl2 = lbl.reshape(fg.shape)
        for k in range(N_PARTS):
            m = (lbl2 == k).astype(np.uint8)
            if not m.any():
                continue
            opened = cv2.dilate(cv2.erode(m, self.kernel), self.kernel)
            out[(opened > 0) & (lbl2 == k)] = k
        return out


class JointEstimate(NamedTuple):
    """Joint positions from one frame.

    Attributes:
        p_robot_m: (8, 3) per part [m] in the robot frame (NaN where the part was not seen).
        p_camera_m: (8, 3) the same in the camera frame [m].
        uv_px: (8, 2) mean pixel of each part after outlier filtering.
        n_pixels: (8,) pixels kept per part.
    """

    p_robot_m: F64
    p_camera_m: F64
    uv_px: F64
    n_pixels: I64


def _median_of_halves(k: NDArray[np.int64]) -> float:
    """``np.median(k)`` of non-negative integers, by counting: the middle value, or the mean of the two."""
    counts = np.cumsum(np.bincount(k))
    n = int(counts[-1])
    lo = int(np.searchsorted(counts, (n - 1) // 2, side="right"))  # order statistic (n - 1) // 2
    hi = int(np.searchsorted(counts, n // 2, side="right"))  # order statistic n // 2
    return (lo + hi) / 2.0


def extract_joints(labels: ArrayLike, depth_m: ArrayLike, K: F64, T_robot_camera: F64,
                   min_pixels: int = 20, outlier_mad: float = 3.0) -> JointEstimate:
    """Mean point of each body part -> 3-D joint (seed 003, §III-A, Fig. 3).

    Outliers: pixels farther than ``outlier_mad`` robust standard deviations (1.4826 MAD) from the
    part's median pixel in u or v are dropped.  The mean (u, v) gets the median depth of the kept
    pixels and is deprojected; the camera point is mapped to the robot frame.

    Args:
        labels: (H, W) part label per pixel (-1: none).
        depth_m: (H, W) depth [m].
        K, T_robot_camera: camera model.
        min_pixels: parts with fewer kept pixels are reported as NaN.
        outlier_mad: outlier threshold.
    """
    L = np.asarray(labels)
    D = np.asarray(depth_m)  # its selected pixels are taken to float64 below, not the whole image
    if L.shape != D.shape:
        raise InputError(f"labels/depth_m: shapes differ ({L.shape} vs {D.shape})")
    check_array(K, "K", shape=(3, 3))
    p_cam = np.full((N_PARTS, 3), np.nan)
    uv = np.full((N_PARTS, 2), np.nan)
    counts = np.zeros(N_PARTS, dtype=np.int64)
    flat = L.ravel()
    valid = (flat >= 0) & (D.ravel() > 0)
    idx_all = np.flatnonzero(valid)
    order = np.argsort(flat[idx_all], kind="stable")
    idx_sorted = idx_all[order]
    bounds = np.searchsorted(flat[idx_sorted], np.arange(N_PARTS + 1))
    W = L.shape[1]
    for k in range(N_PARTS):
        idx = idx_sorted[bounds[k]:bounds[k + 1]]
        if idx.size < min_pixels:
            continue
        v, u = np.divmod(idx, W)
        keep = np.ones(idx.size, dtype=bool)
        for a in (u, v):
            med = _median_of_halves(2 * a) / 2.0  # = np.median(a), by counting (pixel indices are small ints)
            dev = np.abs(a - med)
            sd = 1.4826 * (_median_of_halves((2 * dev).astype(np.int64)) / 2.0) + 1.0
            keep &= dev <= outlier_mad * sd
        if keep.sum() < min_pixels:
            continue
        uk, vk = u[keep].mean(), v[keep].mean()
        z = float(np.median(D.ravel()[idx[keep]].astype(np.float64)))
        p_cam[k] = [(uk - K[0, 2]) / K[0, 0] * z, (vk - K[1, 2]) / K[1, 1] * z, z]
        uv[k] = [uk, vk]
        counts[k] = int(keep.sum())
    p_rob = p_cam @ T_robot_camera[:3, :3].T + T_robot_camera[:3, 3]
    return JointEstimate(p_rob, p_cam, uv, counts)


def sample_training_pixels(labels: ArrayLike, per_part: int, rng: np.random.Generator) -> tuple[I64, I64, I64]:
    """Pick ``per_part`` random pixels of each part (with replacement if a part has fewer; none if absent).

    Seed 003 §IV-A: 504 pixels per image, 63 from each of the eight parts.

    Returns:
        (rows, cols, labels) of the chosen pixels.
    """
    L = np.asarray(labels)
    flat = L.ravel()
    rows, cols, labs = [], [], []
    for k in range(N_PARTS):
        idx = np.flatnonzero(flat == k)
        if idx.size == 0:
            continue
        pick = rng.choice(idx, size=per_part, replace=idx.size < per_part)
        r, c = np.divmod(pick, L.shape[1])
        rows.append(r)
        cols.append(c)
        labs.append(np.full(per_part, k, dtype=np.int64))
    if not rows:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(labs)


class UpperBodyPoseEstimator:
    """Depth frame -> eight 3-D joints in the robot frame (seed 003, §III-A end to end).

    Args:
        forest: trained per-pixel classifier (:class:`~dressbot.perception.forest.RandomisedForest`).
        K: (3, 3) camera intrinsics.
        T_robot_camera: (4, 4) camera pose in the robot frame.
        head: calibrated head cylinder (None: keep the head).
        foreground: foreground parameters.
    """

    def __init__(self, forest: object, K: F64, T_robot_camera: F64, head: HeadAxis | None,
                 foreground: ForegroundConfig | None = None) -> None:
        self.forest = forest
        self.K = np.asarray(K, dtype=float)
        self.T_robot_camera = np.asarray(T_robot_camera, dtype=float)
        self.head = head
        self.foreground = foreground or ForegroundConfig()

    def classify(self, depth_m: ArrayLike) -> tuple[NDArray[np.int8], NDArray[np.float32]]:
        """Per-pixel part labels (H, W) (-1 off the foreground) and the filtered depth image."""
        from dressbot.perception.depth_features import DepthStack
        from dressbot.perception.forest import PixelSamples

        dep, fg = extract_foreground(depth_m, self.K, self.T_robot_camera, self.head, self.foreground)
        out = np.full(dep.shape, -1, dtype=np.int8)
        rr, cc = np.nonzero(fg)
        if rr.size == 0:
            return out, dep
        stack = DepthStack([dep])
        s = PixelSamples(np.zeros(rr.size, np.int64), rr.astype(np.int64), cc.astype(np.int64),
                         dep[rr, cc], np.zeros(rr.size, np.int64))
        out[rr, cc] = self.forest.predict(stack, s)  # type: ignore[attr-defined]
        return out, dep

    def estimate(self, depth_m: ArrayLike) -> JointEstimate:
        """Joints of one depth frame (NaN for parts not seen).

        Raises:
            PerceptionError: nothing in the foreground.
        """
        labels, dep = self.classify(depth_m)
        if not np.any(labels >= 0):
            raise PerceptionError("UpperBodyPoseEstimator: no user in view (empty foreground)")
        return extract_joints(labels, dep, self.K, self.T_robot_camera)

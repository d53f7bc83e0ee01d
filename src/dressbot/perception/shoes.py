"""Shoe-marker recognition from RGB-D (seed 002, §II-C6, Table III).

Pipeline of the paper: the RGB image is converted to HSV; pixels are classified by the HSV ranges of
Table III (OpenCV scale: H in [0, 179], S and V in [0, 255]); the pixels of each colour are clustered
(connected components after a morphological opening) and the centroid of the largest cluster is taken;
the depth image gives its 3-D position in the camera frame, which is transformed to the robot frame
and becomes the shoe's grasp point. A marker that is not on the platform (e.g. in the gripper) makes
its shoe unavailable.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]

#: Table III: HSV ranges (OpenCV scale) of the four markers, colour -> ((H lo, H hi), (S lo, S hi), (V lo, V hi))
TABLE_III_HSV: dict[str, tuple[tuple[int, int], tuple[int, int], tuple[int, int]]] = {
    "blue": ((97, 110), (70, 150), (100, 255)),
    "red": ((167, 179), (150, 220), (100, 255)),
    "green": ((48, 58), (70, 130), (100, 255)),
    "yellow": ((20, 30), (110, 170), (100, 255)),
}


@dataclass(frozen=True)
class ShoeRecognitionConfig:
    """Parameters of the marker recogniser.

    Attributes:
        hsv_ranges: colour -> HSV ranges (default: Table III).
        min_pixels: smallest accepted cluster [px] (chosen).
        open_kernel_px: size of the morphological opening [px] (chosen).
        platform_h_m: platform height in the robot frame [m]; markers farther than
            ``platform_tolerance_m`` from ``platform_h_m + marker_height_m`` are not on the platform.
        marker_height_m: marker height above the platform surface [m].
        platform_tolerance_m: accepted vertical deviation [m] (chosen).
    """

    hsv_ranges: Mapping[str, tuple[tuple[int, int], tuple[int, int], tuple[int, int]]] = field(
        default_factory=lambda: dict(TABLE_III_HSV))
    min_pixels: int = 12
    open_kernel_px: int = 3
    platform_h_m: float | None = None
    marker_height_m: float = 0.09
    platform_tolerance_m: float = 0.05


@dataclass(frozen=True)
class MarkerDetection:
    """One detected marker.

    Attributes:
        color: marker colour.
        uv: (2,) pixel centroid (column, row).
        n_pixels: cluster size [px].
        p_camera: (3,) centroid in the camera optical frame [m].
        p_robot: (3,) centroid in the robot frame [m].
        on_platform: the marker is at the platform height (its shoe is available).
    """

    color: str
    uv: F64
    n_pixels: int
    p_camera: F64
    p_robot: F64
    on_platform: bool


def classify_hsv(rgb: NDArray[np.uint8], config: ShoeRecognitionConfig | None = None) -> dict[str, NDArray[np.bool_]]:
    """Per-colour masks (H, W) of the pixels inside the HSV ranges (after the opening)."""
    import cv2

    cfg = config or ShoeRecognitionConfig()
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InputError(f"rgb: expected an (H, W, 3) uint8 image, got {rgb.shape} {rgb.dtype}")
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    kernel = np.ones((cfg.open_kernel_px, cfg.open_kernel_px), np.uint8)
    out = {}
    for color, ((h0, h1), (s0, s1), (v0, v1)) in cfg.hsv_ranges.items():
        mask = cv2.inRange(hsv, np.array([h0, s0, v0], np.uint8), np.array([h1, s1, v1], np.uint8))
        if cfg.open_kernel_px > 1:
            mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        out[color] = mask > 0
    return out


def recognize_markers(
    rgb: NDArray[np.uint8],
    depth_m: NDArray[np.floating],
    K: ArrayLike,
    T_robot_camera: ArrayLike,
    config: ShoeRecognitionConfig | None = None,
) -> dict[str, MarkerDetection]:
    """Detect the markers of Table III in one RGB-D frame.

    Args:
        rgb: (H, W, 3) uint8 colour image.
        depth_m: (H, W) depth [m] (z in the optical frame; 0 = no return), registered to ``rgb``.
        K: (3, 3) intrinsics.
        T_robot_camera: (4, 4) optical frame (z forward, x right, y down) in the robot frame.
        config: ranges and thresholds.

    Returns:
        colour -> detection, for each colour with a large enough cluster with valid depth.
    """
    import cv2

    cfg = config or ShoeRecognitionConfig()
    Km = check_array(K, "K", shape=(3, 3))
    T = check_array(T_robot_camera, "T_robot_camera", shape=(4, 4))
    depth = np.asarray(depth_m, dtype=np.float64)
    if depth.shape != rgb.shape[:2]:
        raise InputError(f"depth_m: expected shape {rgb.shape[:2]}, got {depth.shape}")
    found: dict[str, MarkerDetection] = {}
    for color, mask in classify_hsv(rgb, cfg).items():
        m8 = mask.astype(np.uint8)
        x0, y0, w, h = cv2.boundingRect(m8)  # clusters only inside the bounding box of the colour's pixels
        if w == 0 or h == 0:
            continue
        roi = m8[y0:y0 + h, x0:x0 + w]
        n, labels, stats, _ = cv2.connectedComponentsWithStats(roi, connectivity=8)
        if n <= 1:
            continue
        best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        if int(stats[best, cv2.CC_STAT_AREA]) < cfg.min_pixels:
            continue
        bx, by, bw, bh = (int(stats[best, k]) for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH,
                                                        cv2.CC_STAT_HEIGHT))
        rr, cc = np.nonzero(labels[by:by + bh, bx:bx + bw] == best)
        rows, cols = rr + y0 + by, cc + x0 + bx
        z = depth[rows, cols]
        ok = z > 0
        if not np.any(ok):
            continue
        # 3-D centroid of the cluster's pixels (each deprojected with its own depth)
        x = (cols[ok] - Km[0, 2]) * z[ok] / Km[0, 0]
        y = (rows[ok] - Km[1, 2]) * z[ok] / Km[1, 1]
        p_cam = np.array([x.mean(), y.mean(), z[ok].mean()])
        p_rob = T[:3, :3] @ p_cam + T[:3, 3]
        on = True
        if cfg.platform_h_m is not None:
            on = abs(p_rob[2] - (cfg.platform_h_m + cfg.marker_height_m)) <= cfg.platform_tolerance_m
        uv = np.array([cols.mean(), rows.mean()])
        found[color] = MarkerDetection(color, uv, int(rows.size), p_cam, p_rob, bool(on))
    return found


def available_shoes(detections: Mapping[str, MarkerDetection]) -> dict[str, F64]:
    """Grasp points (robot frame) of the shoes whose markers lie on the platform."""
    return {c: d.p_robot for c, d in detections.items() if d.on_platform}

"""Picking 3-D points in an RGB-D point cloud by clicking pixels, as seed 001 does.

Seed 001, §3.2: "we use Kinect Sensor to get the 3D coordinates of wrist and shoulder of mannequin by
clicking on real-time point cloud". A click selects a pixel; the point is the deprojection of that pixel
with its measured depth. A click on a depth hole (0 = no return) takes the nearest valid depth within a
small window, as point-cloud viewers pick the nearest displayed point.

Camera convention (``docs/foundation.md``): optical frame, z forward, x right, y down; ``K`` (3, 3)
pinhole intrinsics; depth along the optical axis [m].
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_positive
from dressbot.core.errors import PerceptionError

F64 = NDArray[np.float64]


def project(K: ArrayLike, p_camera: ArrayLike) -> tuple[F64, F64]:
    """Pinhole projection of camera-frame points (n, 3) [m] -> pixels (n, 2) [px] and depths (n,) [m]."""
    Km = check_array(K, "K", shape=(3, 3))
    P = np.atleast_2d(np.asarray(p_camera, dtype=float))
    z = P[:, 2]
    uv = np.c_[Km[0, 0] * P[:, 0] / z + Km[0, 2], Km[1, 1] * P[:, 1] / z + Km[1, 2]]
    return uv, z


def deproject(K: ArrayLike, uv: ArrayLike, depth_m: ArrayLike) -> F64:
    """Inverse of :func:`project`: pixels (n, 2) [px] with depths (n,) [m] -> camera-frame points (n, 3)."""
    Km = check_array(K, "K", shape=(3, 3))
    UV = np.atleast_2d(np.asarray(uv, dtype=float))
    z = np.atleast_1d(np.asarray(depth_m, dtype=float))
    x = (UV[:, 0] - Km[0, 2]) / Km[0, 0] * z
    y = (UV[:, 1] - Km[1, 2]) / Km[1, 1] * z
    return np.c_[x, y, z]


class PickedPoint(NamedTuple):
    """A clicked point: the pixel actually used, its depth and the camera-frame 3-D point."""

    uv_px: F64  # (2,) integer pixel (column, row) whose depth was used
    depth_m: float
    p_camera: F64  # (3,) [m]


def click_pixel(uv_target_px: ArrayLike, noise_px: float, rng: np.random.Generator) -> F64:
    """Where a user's click lands when aiming at ``uv_target_px`` (2,): Gaussian pixel noise, rounded."""
    uv = check_array(uv_target_px, "uv_target_px", shape=(2,))
    check_positive(noise_px, "noise_px", strict=False)
    return np.round(uv + rng.normal(0.0, noise_px, size=2) if noise_px > 0 else uv)


def pick_point(depth_m: ArrayLike, K: ArrayLike, uv_px: ArrayLike, search_radius_px: int = 6) -> PickedPoint:
    """Deproject the clicked pixel ``uv_px`` (2,) of a depth image (H, W) [m] (0 = no return).

    The nearest pixel with a valid depth within ``search_radius_px`` is used.

    Raises:
        PerceptionError: the click is outside the image or no valid depth is near it.
    """
    D = np.asarray(depth_m, dtype=float)
    if D.ndim != 2:
        raise PerceptionError(f"depth_m: expected a (H, W) depth image, got shape {D.shape}")
    h, w = D.shape
    u, v = (int(round(c)) for c in check_array(uv_px, "uv_px", shape=(2,)))
    if not (0 <= u < w and 0 <= v < h):
        raise PerceptionError(f"uv_px: click ({u}, {v}) is outside the {w}x{h} image")
    r = int(search_radius_px)
    u0, u1, v0, v1 = max(0, u - r), min(w, u + r + 1), max(0, v - r), min(h, v + r + 1)
    patch = D[v0:v1, u0:u1]
    valid = np.argwhere(np.isfinite(patch) & (patch > 0))
    if valid.shape[0] == 0:
        raise PerceptionError(f"uv_px: no valid depth within {r} px of ({u}, {v})",
                              hint="click on the body, not on the background or a depth hole")
    rows, cols = valid[:, 0] + v0, valid[:, 1] + u0
    k = int(np.argmin((rows - v) ** 2 + (cols - u) ** 2))
    uv = np.array([cols[k], rows[k]], dtype=float)
    z = float(D[rows[k], cols[k]])
    return PickedPoint(uv, z, deproject(K, uv, z)[0])

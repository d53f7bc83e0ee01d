"""Plain geometric records and primitives shared by the body models, the garment mechanics and perception."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


def vector_norm(v: ArrayLike) -> float:
    """Euclidean norm of a vector [its unit]: the same number as ``float(np.linalg.norm(v))`` (the square
    root of ``v . v``, as numpy forms it), without numpy's wrapper, which costs more than the arithmetic
    for the 3-vectors of the per-step garment and controller code."""
    if type(v) is np.ndarray and v.shape == (3,) and v.dtype == np.float64:
        # a 3-vector in Python floats: ``a.dot(a)`` sums the squares in order (x^2 + y^2) + z^2, and so does
        # this, for a quarter of the cost (equal on 700,000 random vectors over 60 decades, 2026-12-22)
        x, y, z = v.tolist()
        return math.sqrt(x * x + y * y + z * z)
    a = np.asarray(v, dtype=np.float64).ravel(order="K")
    return math.sqrt(a.dot(a))


def cross3(a: ArrayLike, b: ArrayLike) -> F64:
    """Cross product (3,) of two 3-vectors: ``np.cross``'s numbers (its formula, the same products and
    differences), without its per-call set-up, which costs ~10x the arithmetic for one pair."""
    a0, a1, a2 = np.asarray(a, dtype=np.float64).tolist()
    b0, b1, b2 = np.asarray(b, dtype=np.float64).tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _frozen(a: F64) -> F64:
    """``a`` made read-only (a cached array shared by every reader)."""
    a.flags.writeable = False
    return a


class Pose(NamedTuple):
    """A rigid pose: position ``p`` (3,) [m] and rotation ``R`` (3, 3) (in the frame a caller names)."""

    p: F64
    R: F64


@dataclass(frozen=True)
class BodyCapsule:
    """A body component as a capsule from ``base`` (b_j1) to ``tip`` (b_j2) with ``radius_m`` (rho_j)."""

    name: str
    base: tuple[float, float, float]
    tip: tuple[float, float, float]
    radius_m: float

    # The derived arrays are computed once per capsule and shared, read-only: the garment mechanics read
    # them several times per control step (they were ~10 % of a glove trial's CPU when recomputed).
    @functools.cached_property
    def base_array(self) -> F64:
        return _frozen(np.asarray(self.base, dtype=float))

    @functools.cached_property
    def tip_array(self) -> F64:
        return _frozen(np.asarray(self.tip, dtype=float))

    @functools.cached_property
    def length_m(self) -> float:
        """l_j = |b_j2 - b_j1| [m]."""
        return float(np.linalg.norm(self.base_array - self.tip_array))

    @functools.cached_property
    def axis(self) -> F64:
        """Unit axis a_j from the tip to the base."""
        d = self.base_array - self.tip_array
        return _frozen(d / np.linalg.norm(d))

    def point_at_depth(self, depth_m: float) -> F64:
        """Point on the axis at insertion depth ``s`` [m] from the tip."""
        return self.tip_array + depth_m * self.axis

    def surface_distance_m(self, points_m: F64) -> F64:
        """Distance of points (n, 3) [m] from the capsule's surface (negative inside) [m]."""
        p = np.asarray(points_m, dtype=float).reshape(-1, 3)
        tip, axis = self.tip_array, self.axis
        s = np.clip((p - tip) @ axis, 0.0, self.length_m)
        return np.linalg.norm(p - (tip + s[:, None] * axis), axis=1) - self.radius_m


def _point3(v: ArrayLike, name: str) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape == (2,):
        return (float(a[0]), float(a[1]), 0.0)
    if a.shape == (3,):
        return (float(a[0]), float(a[1]), float(a[2]))
    raise InputError(f"{name}: expected a 2-D or 3-D point, got shape {np.shape(v)}")


def segment_distance(a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike) -> float:
    """Smallest distance between the segments ``a0 a1`` and ``b0 b1`` (2-D or 3-D points) [m].

    Minimises ``|a0 + s (a1 - a0) - b0 - t (b1 - b0)|`` over ``s, t`` in [0, 1] as in Ericson,
    *Real-Time Collision Detection* (2005), §5.1.9: the minimiser in ``s`` of the two lines, clamped, then
    the best ``t`` for it; if that ``t`` leaves [0, 1] it is clamped and ``s`` re-optimised. Zero-length
    segments (points) are handled explicitly. The line minimiser is written with cross products,
    ``s = (d1 x d2) . (d2 x r) / |d1 x d2|^2`` (Lagrange's identity applied to the usual
    ``(b f - c e) / (a e - b^2)``): its relative error grows as eps / sin(angle) instead of
    eps / sin^2(angle), so nearly parallel segments need no threshold; for exactly parallel ones
    (``d1 x d2 = 0``) any ``s`` is a line minimiser and ``s = 0`` is taken. The distance is then
    accurate to a few eps of the coordinates at every angle.
    """
    px, py, pz = _point3(a0, "a0")
    qx, qy, qz = _point3(a1, "a1")
    ux, uy, uz = _point3(b0, "b0")
    vx, vy, vz = _point3(b1, "b1")
    d1x, d1y, d1z = qx - px, qy - py, qz - pz
    d2x, d2y, d2z = vx - ux, vy - uy, vz - uz
    rx, ry, rz = px - ux, py - uy, pz - uz
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a == 0.0 and e == 0.0:
        s, t = 0.0, 0.0
    elif a == 0.0:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e == 0.0:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            nx, ny, nz = d1y * d2z - d1z * d2y, d1z * d2x - d1x * d2z, d1x * d2y - d1y * d2x  # d1 x d2
            mx, my, mz = d2y * rz - d2z * ry, d2z * rx - d2x * rz, d2x * ry - d2y * rx  # d2 x r
            den = nx * nx + ny * ny + nz * nz
            s = min(max((nx * mx + ny * my + nz * mz) / den, 0.0), 1.0) if den > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    wx, wy, wz = rx + s * d1x - t * d2x, ry + s * d1y - t * d2y, rz + s * d1z - t * d2z
    return math.sqrt(wx * wx + wy * wy + wz * wz)


#: squared length below which a segment is treated as a point [m^2]
_DEGENERATE_M2 = 1e-12


def segment_distances(p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike) -> F64:
    """:func:`segment_distance` for many segment pairs at once (numpy broadcasting), e.g. all link pairs of
    two polylines [m].

    Args:
        p0, p1, q0, q1: end points (..., 3) [m]; leading dimensions broadcast.

    Returns:
        Distances (...) [m] (a 0-d array for single segments).

    The closest points ``p0 + s d1`` and ``q0 + t d2`` minimise a convex quadratic over the unit square:
    the unconstrained ``s`` (clamped) gives ``t``, which is clamped and gives ``s`` again; parallel
    segments (zero determinant) start from ``s = 0``, degenerate ones are points.
    """
    P0, P1, Q0, Q1 = (np.asarray(x, dtype=float) for x in (p0, p1, q0, q1))
    d1, d2, w = P1 - P0, Q1 - Q0, P0 - Q0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, w)
    f = np.einsum("...i,...i->...", d2, w)
    den = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(den > _DEGENERATE_M2 * np.maximum(a * e, _DEGENERATE_M2),
                     np.clip((b * f - c * e) / den, 0.0, 1.0), 0.0)
        t = np.where(e > _DEGENERATE_M2, np.clip((b * s + f) / e, 0.0, 1.0), 0.0)
        s = np.where(a > _DEGENERATE_M2, np.clip((b * t - c) / a, 0.0, 1.0), 0.0)
    diff = P0 + s[..., None] * d1 - (Q0 + t[..., None] * d2)
    out: F64 = np.sqrt(np.einsum("...i,...i->...", diff, diff))
    return out

"""Clearance of image points and of the two-point opening object from an obstacle mask.

An obstacle pixel (row ``i``, column ``j``) is the closed unit square centred on ``(u, v) = (j, i)``;
everything outside the image box ``(-0.5, W - 0.5) x (-0.5, H - 0.5)`` is an obstacle too. A point
``p`` with positive clearance (Euclidean distance from the obstacle set) therefore rounds to a free
pixel inside the image, which is :class:`~dressbot.planning.image_planner.OpeningObject`'s validity.

The clearance of a point is computed from a distance transform of the pixel centres (one
``cv2.distanceTransform`` per mask): far from obstacles it is a lower bound (the transform minus the
pixel geometry, at most 1.5 px short), and within ``NEAR_PX`` of an obstacle it is exact (the
obstacle squares in a small window are measured). The opening object ``xi +- offset`` (seed 000 §III-D)
has the clearance ``min(d(xi + offset), d(xi - offset))``, which is 1-Lipschitz in ``xi``: a straight
motion whose sampled clearances ``c0, c1`` at the ends of every piece of length ``l`` satisfy
``(c0 + c1 - l) / 2 >= margin`` keeps at least ``margin`` from the obstacles everywhere, which is how
:meth:`ClearanceField.motion_free` validates motions (bisecting pieces until they are certified, a
sample is closer than ``margin``, or a piece is short enough for an exact test against the few
obstacle squares around it), instead of stepping pixel by pixel.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_positive
from dressbot.core.errors import InputError
from dressbot.core.jit import njit

F64 = NDArray[np.float64]

#: distance below which the clearance is computed exactly from the obstacle squares [px]
NEAR_PX = 1.5
#: half the diagonal of a pixel, plus float32 headroom of the distance transform [px]
_HALF_DIAG_PX = 0.5 * math.sqrt(2.0) + 1e-4
#: pieces of one motion check waiting to be bisected (a motion up to 4000 px long fits)
_QUEUE = 4096
#: pieces of a motion at most this long that the clearance bound does not certify are checked exactly
#: against the obstacle squares near them (a motion grazing an obstacle at ``margin + eps`` over a
#: length ``l`` would otherwise need ``l / (2 eps)`` bisections) [px]
EXACT_PIECE_PX = 2.0


@njit
def _k_point_clearance(pad, dist, u, v):
    """Clearance of the image point (u, v) [px]; <= 0 in collision (see the module docstring)."""
    H = pad.shape[0] - 2
    W = pad.shape[1] - 2
    db = min(u + 0.5, W - 0.5 - u, v + 0.5, H - 0.5 - v)
    if db <= 0.0:
        return db
    j = int(math.floor(u + 0.5))
    i = int(math.floor(v + 0.5))
    r = math.hypot(u - j, v - i)
    dc = float(dist[i + 1, j + 1])  # centre (i, j) to the nearest obstacle centre, border ring included
    lb = dc - r - _HALF_DIAG_PX
    if lb >= NEAR_PX:
        return min(lb, db)
    ub = min(dc + r, db)
    best = db
    i0 = max(0, int(math.ceil(v - ub - 0.5)))
    i1 = min(H - 1, int(math.floor(v + ub + 0.5)))
    j0 = max(0, int(math.ceil(u - ub - 0.5)))
    j1 = min(W - 1, int(math.floor(u + ub + 0.5)))
    for ii in range(i0, i1 + 1):
        ey = max(abs(v - ii) - 0.5, 0.0)
        if ey >= best:
            continue
        for jj in range(j0, j1 + 1):
            if pad[ii + 1, jj + 1]:
                ex = max(abs(u - jj) - 0.5, 0.0)
                d = math.sqrt(ex * ex + ey * ey)
                if d < best:
                    best = d
    return best


@njit
def _k_opening_clearance(pad, dist, du, dv, u, v):
    """Clearance of the opening object ``xi +- offset`` at xi = (u, v) [px]."""
    a = _k_point_clearance(pad, dist, u + du, v + dv)
    if a <= 0.0:
        return a
    return min(a, _k_point_clearance(pad, dist, u - du, v - dv))


@njit
def _k_opening_clearance_many(pad, dist, du, dv, xy):
    out = np.empty(xy.shape[0])
    for k in range(xy.shape[0]):
        out[k] = _k_opening_clearance(pad, dist, du, dv, xy[k, 0], xy[k, 1])
    return out


@njit
def _k_point_clearance_many(pad, dist, xy):
    out = np.empty(xy.shape[0])
    for k in range(xy.shape[0]):
        out[k] = _k_point_clearance(pad, dist, xy[k, 0], xy[k, 1])
    return out


@njit
def _k_segment_box_distance(ax, ay, bx, by, x0, y0, x1, y1):
    """Euclidean distance between the segment a-b and the closed box [x0, x1] x [y0, y1]."""
    # Liang-Barsky clipping: does the segment meet the box?
    ex = bx - ax
    ey = by - ay
    t0 = 0.0
    t1 = 1.0
    meets = True
    for k in range(4):
        if k == 0:
            p, q = -ex, ax - x0
        elif k == 1:
            p, q = ex, x1 - ax
        elif k == 2:
            p, q = -ey, ay - y0
        else:
            p, q = ey, y1 - ay
        if p == 0.0:
            if q < 0.0:
                meets = False
                break
        else:
            t = q / p
            if p < 0.0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
            if t0 > t1:
                meets = False
                break
    if meets:
        return 0.0
    # disjoint convex sets: the distance is attained at a vertex of one of them
    best = math.inf
    for k in range(2):
        px = ax if k == 0 else bx
        py = ay if k == 0 else by
        dx = max(x0 - px, 0.0, px - x1)
        dy = max(y0 - py, 0.0, py - y1)
        best = min(best, math.sqrt(dx * dx + dy * dy))
    ll = ex * ex + ey * ey
    for k in range(4):
        cx = x0 if k % 2 == 0 else x1
        cy = y0 if k < 2 else y1
        t = 0.0 if ll == 0.0 else min(max(((cx - ax) * ex + (cy - ay) * ey) / ll, 0.0), 1.0)
        best = min(best, math.hypot(ax + t * ex - cx, ay + t * ey - cy))
    return best


@njit
def _k_point_segment_free(pad, ax, ay, bx, by, margin):
    """True if the image segment a-b keeps ``margin`` from every obstacle square and the image border."""
    H = pad.shape[0] - 2
    W = pad.shape[1] - 2
    for k in range(2):  # the distance from a convex set's complement is concave along a segment
        px = ax if k == 0 else bx
        py = ay if k == 0 else by
        if min(px + 0.5, W - 0.5 - px, py + 0.5, H - 0.5 - py) < margin:
            return False
    reach = margin + 0.5
    i0 = max(0, int(math.ceil(min(ay, by) - reach)))
    i1 = min(H - 1, int(math.floor(max(ay, by) + reach)))
    j0 = max(0, int(math.ceil(min(ax, bx) - reach)))
    j1 = min(W - 1, int(math.floor(max(ax, bx) + reach)))
    for ii in range(i0, i1 + 1):
        for jj in range(j0, j1 + 1):
            if pad[ii + 1, jj + 1] and _k_segment_box_distance(ax, ay, bx, by, jj - 0.5, ii - 0.5, jj + 0.5,
                                                               ii + 0.5) < margin:
                return False
    return True


@njit
def _k_piece_free(pad, du, dv, ax, ay, bx, by, margin):
    """Exact check of a short motion of the opening object a -> b (both of its points)."""
    return (_k_point_segment_free(pad, ax + du, ay + dv, bx + du, by + dv, margin)
            and _k_point_segment_free(pad, ax - du, ay - dv, bx - du, by - dv, margin))


@njit
def _k_motion_free(pad, dist, du, dv, ax, ay, ca, bx, by, cb, margin, queue):
    """True if the straight motion of the opening object a -> b keeps ``margin`` everywhere.

    ``ca``, ``cb`` are the (lower bounds of the) clearances at a and b; ``queue`` is a work array
    (``new_queue()``) of pieces waiting to be bisected.
    """
    if ca < margin or cb < margin:
        return False
    ex = bx - ax
    ey = by - ay
    length = math.hypot(ex, ey)
    if ca + cb - length >= 2.0 * margin:
        return True
    # breadth first: a collision is found at the coarsest spacing that hits it
    cap = queue.shape[0]
    queue[0, 0] = 0.0
    queue[0, 1] = ca
    queue[0, 2] = 1.0
    queue[0, 3] = cb
    head = 0
    size = 1
    while size > 0:
        t0 = queue[head, 0]
        c0 = queue[head, 1]
        t1 = queue[head, 2]
        c1 = queue[head, 3]
        head = (head + 1) % cap
        size -= 1
        piece = (t1 - t0) * length
        if c0 + c1 - piece >= 2.0 * margin:
            continue
        if piece <= EXACT_PIECE_PX:
            if not _k_piece_free(pad, du, dv, ax + t0 * ex, ay + t0 * ey, ax + t1 * ex, ay + t1 * ey, margin):
                return False
            continue
        if size + 2 > cap:
            return False
        tm = 0.5 * (t0 + t1)
        cm = _k_opening_clearance(pad, dist, du, dv, ax + tm * ex, ay + tm * ey)
        if cm < margin:
            return False
        tail = (head + size) % cap
        queue[tail, 0] = t0
        queue[tail, 1] = c0
        queue[tail, 2] = tm
        queue[tail, 3] = cm
        tail = (tail + 1) % cap
        queue[tail, 0] = tm
        queue[tail, 1] = cm
        queue[tail, 2] = t1
        queue[tail, 3] = c1
        size += 2
    return True


def new_queue() -> F64:
    """Work array of :func:`_k_motion_free` (allocated once per planning call, not per motion)."""
    return np.empty((_QUEUE, 4))


class ClearanceField:
    """Clearances from an obstacle mask (see the module docstring).

    Args:
        obstacle_mask: (H, W) bool, True where the obstacle (the hand's silhouette) is.
    """

    def __init__(self, obstacle_mask: NDArray[np.bool_]) -> None:
        m = np.asarray(obstacle_mask)
        if m.ndim != 2 or min(m.shape) < 1:
            raise InputError(f"obstacle_mask: expected shape (H, W), got {m.shape}")
        self.height, self.width = m.shape
        pad = np.ones((self.height + 2, self.width + 2), dtype=np.uint8)
        pad[1:-1, 1:-1] = m.astype(bool)
        #: (H + 2, W + 2) uint8 mask with a ring of obstacle pixels around the image
        self.pad = pad
        #: (H + 2, W + 2) float32 distance of each (padded) pixel centre from the nearest obstacle centre [px]
        self.dist_px = cv2.distanceTransform((pad == 0).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        self._corners: tuple[F64, F64, F64] | None = None

    def convex_corners(self) -> tuple[F64, F64, F64]:
        """Corners of the obstacle set at which a shortest path can bend.

        A grid corner with one obstacle pixel among its four is a convex corner; one with two diagonal
        obstacle pixels (a pinch) is listed once per free pixel, as the side a path may wrap it from.

        Returns:
            positions (n, 2) (u, v) [px]; sides (n, 2) unit-diagonal signs pointing into the free pixel
            the corner is seen from; kinds (n,) +1 for a convex corner, -1 for a pinch. A motion
            direction ``d`` leaving a corner is tangent to it when ``kind * (sx dx) * (sy dy) <= 0``.
        """
        if self._corners is None:
            P = self.pad.astype(bool)
            cells = (P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:])  # top-left, top-right, bottom-left, bottom-right
            toward = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])
            cnt = sum(c.astype(np.int8) for c in cells)
            pos, side, kind = [], [], []
            for k, c in enumerate(cells):
                r, q = np.nonzero((cnt == 1) & c)
                pos.append(np.column_stack([q - 0.5, r - 0.5]))
                side.append(np.repeat(-toward[k][None], len(r), axis=0))
                kind.append(np.ones(len(r)))
            for diag, free in (((0, 3), (1, 2)), ((1, 2), (0, 3))):
                r, q = np.nonzero((cnt == 2) & cells[diag[0]] & cells[diag[1]])
                for k in free:
                    pos.append(np.column_stack([q - 0.5, r - 0.5]))
                    side.append(np.repeat(toward[k][None], len(r), axis=0))
                    kind.append(-np.ones(len(r)))
            self._corners = (np.concatenate(pos).astype(float), np.concatenate(side), np.concatenate(kind))
        return self._corners

    def point_clearance_px(self, points_px: ArrayLike) -> F64:
        """(n,) clearance of image points (n, 2) (u, v) [px]; exact below ``NEAR_PX``, <= 0 in collision."""
        P = check_array(points_px, "points_px", shape=(None, 2))
        return np.asarray(_k_point_clearance_many(self.pad, self.dist_px, np.ascontiguousarray(P)))

    def opening_clearance_px(self, xi_px: ArrayLike, offset_px: ArrayLike) -> F64:
        """(n,) clearance of the opening object ``xi +- offset`` for features (n, 2) [px]."""
        P = check_array(xi_px, "xi_px", shape=(None, 2))
        o = check_array(offset_px, "offset_px", shape=(2,))
        return np.asarray(_k_opening_clearance_many(self.pad, self.dist_px, float(o[0]), float(o[1]),
                                                    np.ascontiguousarray(P)))

    def motion_free(self, a_px: ArrayLike, b_px: ArrayLike, offset_px: ArrayLike, margin_px: float) -> bool:
        """True if the opening object keeps ``margin_px`` from the obstacles on the straight motion a -> b."""
        a = check_array(a_px, "a_px", shape=(2,))
        b = check_array(b_px, "b_px", shape=(2,))
        o = check_array(offset_px, "offset_px", shape=(2,))
        check_positive(margin_px, "margin_px")
        ca, cb = self.opening_clearance_px(np.stack([a, b]), o)
        return bool(_k_motion_free(self.pad, self.dist_px, float(o[0]), float(o[1]), float(a[0]), float(a[1]),
                                   float(ca), float(b[0]), float(b[1]), float(cb), float(margin_px), new_queue()))


__all__ = ["EXACT_PIECE_PX", "NEAR_PX", "ClearanceField"]

"""Exact shortest path of the opening object in an obstacle mask (the reference for the planners).

The obstacle set is the union of the obstacle pixels' closed unit squares and the outside of the image
(:mod:`dressbot.planning.clearance`); the opening object ``xi +- offset`` (seed 000 §III-D) collides
when either point lies in its interior, so in ``xi`` the obstacles are two translated copies of it.
Among polygonal obstacles a shortest path is a polyline whose inner vertices are convex obstacle
corners, and whose segments are tangent to the corners they leave (the reduced visibility graph); its
length is the infimum of the lengths of collision-free paths. This module builds that graph over all
convex corners of both copies, with each candidate segment tested exactly against the pixel squares it
crosses (a segment may touch the obstacles but not enter them, run between two obstacle pixels, or
squeeze through a pinch of two diagonal pixels), and runs Dijkstra on it.

It costs seconds on a glove image (thousands of corners), so it is a reference for tests and
benchmarks, not a planner.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from dressbot.core.checks import check_array
from dressbot.core.errors import PlanningError
from dressbot.core.jit import njit
from dressbot.planning.clearance import ClearanceField, _k_point_clearance

F64 = NDArray[np.float64]

#: squares shrink by this much before a segment counts as entering them (round-off of shifted corners) [px]
EPS_PX = 1e-7


@njit
def _k_blocked(pad, ax, ay, bx, by, pinches, eps):
    """True if the image segment a-b enters the interior of the obstacle set of ``pad``."""
    H = pad.shape[0] - 2
    W = pad.shape[1] - 2
    ex = bx - ax
    ey = by - ay
    # the image box is convex: the segment stays inside if its ends do
    for k in range(2):
        px = ax if k == 0 else bx
        py = ay if k == 0 else by
        if px < -0.5 - eps or px > W - 0.5 + eps or py < -0.5 - eps or py > H - 0.5 + eps:
            return True
    length = math.hypot(ex, ey)
    if length < eps:
        return False
    # pinches (two diagonal obstacle pixels) crossed in the segment's interior
    for q in range(pinches.shape[0]):
        cx = pinches[q, 0]
        cy = pinches[q, 1]
        t = ((cx - ax) * ex + (cy - ay) * ey) / (length * length)
        if t * length > eps and (1.0 - t) * length > eps:
            if math.hypot(ax + t * ex - cx, ay + t * ey - cy) < eps:
                return True
    # iterate over the slabs of the major axis; in each, the cells the segment's minor extent overlaps
    major_x = abs(ex) >= abs(ey)
    a0 = ax if major_x else ay
    a1 = bx if major_x else by
    b0 = ay if major_x else ax
    b1 = by if major_x else bx
    lo = min(a0, a1)
    hi = max(a0, a1)
    slope = (b1 - b0) / (a1 - a0)
    n_major = W if major_x else H
    n_minor = H if major_x else W
    k0 = max(int(math.floor(lo + 0.5)), 0)
    k1 = min(int(math.floor(hi + 0.5)), n_major - 1)
    # a segment on a grid line of the minor axis (b = m + 0.5, slope 0) runs between two rows of cells
    on_line = abs(b1 - b0) < eps and abs((b0 + 0.5) - round(b0 + 0.5)) < eps
    for k in range(k0, k1 + 1):
        s0 = max(lo, k - 0.5 + eps)
        s1 = min(hi, k + 0.5 - eps)
        if s0 > s1:
            continue
        y0 = b0 + slope * (s0 - a0)
        y1 = b0 + slope * (s1 - a0)
        ylo = min(y0, y1)
        yhi = max(y0, y1)
        if on_line:
            m = int(round(b0 + 0.5))  # the line between cells m - 1 and m
            c_lo = m - 1
            c_hi = m
            occ_lo = True if (c_lo < 0 or c_lo >= n_minor) else (
                pad[c_lo + 1, k + 1] != 0 if major_x else pad[k + 1, c_lo + 1] != 0)
            occ_hi = True if (c_hi < 0 or c_hi >= n_minor) else (
                pad[c_hi + 1, k + 1] != 0 if major_x else pad[k + 1, c_hi + 1] != 0)
            if occ_lo and occ_hi:
                return True
            continue
        r0 = int(math.floor(ylo + 0.5 - eps))
        r1 = int(math.floor(yhi + 0.5 + eps))
        for r in range(r0, r1 + 1):
            if r - 0.5 + eps > yhi or r + 0.5 - eps < ylo:
                continue
            occ = True if (r < 0 or r >= n_minor) else (pad[r + 1, k + 1] != 0 if major_x else pad[k + 1, r + 1] != 0)
            if not occ:
                continue
            # the piece of the segment within the slab, clipped to the cell's shrunk extent in b
            if slope == 0.0:
                return True
            t0 = (r - 0.5 + eps - b0) / slope + a0
            t1 = (r + 0.5 - eps - b0) / slope + a0
            c0 = max(s0, min(t0, t1))
            c1 = min(s1, max(t0, t1))
            if c1 - c0 > eps:
                return True
    return False


@njit
def _k_edges(pad, pinches, du, dv, X, side, kind, eps):
    """All free, tangent edges between the nodes X (n, 2) (kind 0: no tangency condition)."""
    n = X.shape[0]
    cap = 1024
    ii = np.empty(cap, dtype=np.int64)
    jj = np.empty(cap, dtype=np.int64)
    ww = np.empty(cap)
    m = 0
    for i in range(n):
        for j in range(i + 1, n):
            ex = X[j, 0] - X[i, 0]
            ey = X[j, 1] - X[i, 1]
            d2 = ex * ex + ey * ey
            if d2 < eps * eps:
                continue
            ok = True
            for end in range(2):
                q = i if end == 0 else j
                sx = side[q, 0] * (ex if end == 0 else -ex)
                sy = side[q, 1] * (ey if end == 0 else -ey)
                if kind[q] > 0 and sx * sy > eps * d2:  # convex corner: the segment's line is tangent
                    ok = False
                if kind[q] < 0 and (sx < -eps or sy < -eps):  # pinch: the segment leaves into its side
                    ok = False
            if not ok:
                continue
            if _k_blocked(pad, X[i, 0] + du, X[i, 1] + dv, X[j, 0] + du, X[j, 1] + dv, pinches, eps):
                continue
            if _k_blocked(pad, X[i, 0] - du, X[i, 1] - dv, X[j, 0] - du, X[j, 1] - dv, pinches, eps):
                continue
            if m == cap:
                cap *= 2
                ii2 = np.empty(cap, dtype=np.int64)
                jj2 = np.empty(cap, dtype=np.int64)
                ww2 = np.empty(cap)
                ii2[:m] = ii[:m]
                jj2[:m] = jj[:m]
                ww2[:m] = ww[:m]
                ii, jj, ww = ii2, jj2, ww2
            ii[m] = i
            jj[m] = j
            ww[m] = math.sqrt(d2)
            m += 1
    return ii[:m], jj[:m], ww[:m]


def shortest_opening_path(obstacle_mask: NDArray[np.bool_], start_px: ArrayLike, goal_px: ArrayLike,
                          offset_px: ArrayLike) -> tuple[F64, float]:
    """Exact shortest path of the opening object (module docstring).

    Args:
        obstacle_mask: (H, W) bool silhouette.
        start_px, goal_px: (2,) feature positions (u, v) [px].
        offset_px: (2,) offset from the feature to one point of the opening object [px].

    Returns:
        (waypoints (n, 2) [px], length [px]). The waypoints touch obstacle corners (a planner keeps a
        margin, so its paths are a little longer).

    Raises:
        PlanningError: the start or goal is in collision, or the goal is not reachable.
    """
    field = ClearanceField(obstacle_mask)
    s = check_array(start_px, "start_px", shape=(2,))
    g = check_array(goal_px, "goal_px", shape=(2,))
    o = check_array(offset_px, "offset_px", shape=(2,))
    for name, p in (("start_px", s), ("goal_px", g)):
        if min(_k_point_clearance(field.pad, field.dist_px, p[0] + o[0], p[1] + o[1]),
               _k_point_clearance(field.pad, field.dist_px, p[0] - o[0], p[1] - o[1])) <= 0.0:
            raise PlanningError(f"{name}: the opening object at {p.round(2).tolist()} collides with the mask")
    pos, side, kind = field.convex_corners()
    pinches = np.unique(pos[kind < 0], axis=0) if np.any(kind < 0) else np.zeros((0, 2))
    nodes, sides, kinds = [s[None], g[None]], [np.zeros((2, 2))], [np.zeros(2)]
    for sgn in (1.0, -1.0):  # corners touched by xi + offset (xi = c - offset) and by xi - offset
        X = pos - sgn * o
        other = X - sgn * o  # the other point of the object at that xi
        free = np.array([_k_point_clearance(field.pad, field.dist_px, float(x), float(y)) > EPS_PX
                         for x, y in other]) if len(X) else np.zeros(0, dtype=bool)
        nodes.append(X[free])
        sides.append(side[free])
        kinds.append(kind[free])
    X = np.ascontiguousarray(np.concatenate(nodes))
    S = np.ascontiguousarray(np.concatenate(sides))
    K = np.ascontiguousarray(np.concatenate([np.zeros(0), *kinds]))
    ii, jj, ww = _k_edges(field.pad, np.ascontiguousarray(pinches), float(o[0]), float(o[1]), X, S, K, EPS_PX)
    n = len(X)
    graph = coo_matrix((ww, (ii, jj)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        raise PlanningError("the goal is not reachable from the start (exact visibility graph)")
    chain = [1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    return X[chain[::-1]].copy(), float(dist[1])


__all__ = ["EPS_PX", "shortest_opening_path"]

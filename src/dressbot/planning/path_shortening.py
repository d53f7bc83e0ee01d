"""Shortening of a free path of the opening object: shortcuts, then pulled onto obstacle corners.

A sampling planner's path zigzags between its tree nodes. It is shortened in two steps:

1. shortcuts: the shortest sub-polyline of the path through straight free motions between any two of
   its vertices (a dynamic programme);
2. corners: among polygonal obstacles a shortest path bends only at convex obstacle corners and leaves
   each tangentially. For the opening object these are the mask's corners translated by ``-offset``
   (where ``xi + offset`` touches them) and by ``+offset`` (:meth:`ClearanceField.convex_corners`).
   The corners within ``radius_px`` of the path, moved ``push`` px along both axes into the free pixel
   they are seen from, join the path's own vertices in a graph whose edges are free tangent motions,
   and the shortest path in it (lazy A*) replaces the path; repeated while that shortens it.

Step 2 finds the shortest path of the path's homotopy class when the corners it wraps lie within
``radius_px`` of it (the result is never longer than the input: its own segments are in the graph).
The remaining excess over the exact shortest path comes from the margin and the push (a few
hundredths of a pixel per corner). Which homotopy class the path is in is the planner's business.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_positive
from dressbot.core.jit import njit
from dressbot.planning.clearance import _QUEUE, ClearanceField, _k_motion_free, _k_opening_clearance

F64 = NDArray[np.float64]
_INF = math.inf
#: slack of the tangency test at a pushed corner, as a fraction of the squared motion length [-]
_TANGENT_TOL = 0.02
#: corner-graph passes at most (each one starts from the previous one's path)
_MAX_PASSES = 4


@njit
def _k_shortcut(pad, dist, du, dv, Q, margin):
    """Shortest sub-polyline of the free polyline Q (n, 2) by straight shortcuts between its points
    (a dynamic programme over all pairs; Q's own segments are free)."""
    nq = Q.shape[0]
    cq = np.empty(nq)
    for i in range(nq):
        cq[i] = _k_opening_clearance(pad, dist, du, dv, Q[i, 0], Q[i, 1])
    cost = np.full(nq, _INF)
    prev = -np.ones(nq, dtype=np.int64)
    queue = np.empty((_QUEUE, 4))
    cost[0] = 0.0
    for j in range(1, nq):
        for i in range(j):
            if cost[i] == _INF:
                continue
            d = math.hypot(Q[j, 0] - Q[i, 0], Q[j, 1] - Q[i, 1])
            c = cost[i] + d + 1e-9  # a hair per segment: fewer vertices among equal lengths
            if c >= cost[j]:
                continue
            if i == j - 1 or _k_motion_free(pad, dist, du, dv, Q[i, 0], Q[i, 1], cq[i],
                                                               Q[j, 0], Q[j, 1], cq[j], margin, queue):
                cost[j] = c
                prev[j] = i
    cnt = 0
    k = nq - 1
    while k >= 0:
        cnt += 1
        k = prev[k]
    out = np.empty((cnt, 2))
    k = nq - 1
    for s in range(cnt - 1, -1, -1):
        out[s, 0] = Q[k, 0]
        out[s, 1] = Q[k, 1]
        k = prev[k]
    return out


@njit
def _k_length(W):
    s = 0.0
    for i in range(W.shape[0] - 1):
        s += math.hypot(W[i + 1, 0] - W[i, 0], W[i + 1, 1] - W[i, 1])
    return s


@njit
def _k_point_polyline_distance(x, y, W):
    best = _INF
    for i in range(W.shape[0] - 1):
        ex = W[i + 1, 0] - W[i, 0]
        ey = W[i + 1, 1] - W[i, 1]
        ll = ex * ex + ey * ey
        t = 0.0 if ll == 0.0 else min(max(((x - W[i, 0]) * ex + (y - W[i, 1]) * ey) / ll, 0.0), 1.0)
        best = min(best, math.hypot(W[i, 0] + t * ex - x, W[i, 1] + t * ey - y))
    return best


@njit
def _k_corner_graph(pad, dist, du, dv, W, cpos, cside, ckind, margin, radius, push):
    """Shortest path from W[0] to W[-1] over W's vertices and the obstacle corners within ``radius`` of W
    (step 2 of the module docstring; lazy A*: motions are checked when a node is expanded)."""
    nw = W.shape[0]
    nc = cpos.shape[0]
    X = np.empty((nw + 2 * nc, 2))
    S = np.zeros((nw + 2 * nc, 2))
    F = np.zeros(nw + 2 * nc)
    for i in range(nw):
        X[i, 0] = W[i, 0]
        X[i, 1] = W[i, 1]
    n = nw
    for c in range(nc):
        for sgn in (-1.0, 1.0):
            x = cpos[c, 0] + sgn * du + push * cside[c, 0]
            y = cpos[c, 1] + sgn * dv + push * cside[c, 1]
            if _k_point_polyline_distance(x, y, W) > radius:
                continue
            if _k_opening_clearance(pad, dist, du, dv, x, y) < margin:
                continue
            X[n, 0] = x
            X[n, 1] = y
            S[n, 0] = cside[c, 0]
            S[n, 1] = cside[c, 1]
            F[n] = ckind[c]
            n += 1
    goal = nw - 1
    cx = np.empty(n)
    for i in range(n):
        cx[i] = _k_opening_clearance(pad, dist, du, dv, X[i, 0], X[i, 1])
    g = np.full(n, _INF)
    prev = -np.ones(n, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    queue = np.empty((_QUEUE, 4))
    g[0] = 0.0
    while True:
        u = -1
        fu = _INF
        for i in range(n):
            if not closed[i] and g[i] < _INF:
                f = g[i] + math.hypot(X[goal, 0] - X[i, 0], X[goal, 1] - X[i, 1])
                if f < fu:
                    fu = f
                    u = i
        if u < 0 or u == goal:
            break
        closed[u] = True
        for v in range(n):
            if closed[v] or v == u:
                continue
            ex = X[v, 0] - X[u, 0]
            ey = X[v, 1] - X[u, 1]
            dd = ex * ex + ey * ey
            nd = g[u] + math.sqrt(dd)
            if nd >= g[v]:
                continue
            if F[u] != 0.0 and F[u] * (S[u, 0] * ex) * (S[u, 1] * ey) > _TANGENT_TOL * dd:
                continue
            if F[v] != 0.0 and F[v] * (S[v, 0] * ex) * (S[v, 1] * ey) > _TANGENT_TOL * dd:
                continue
            known = u < nw and v == u + 1
            if known or _k_motion_free(pad, dist, du, dv, X[u, 0], X[u, 1], cx[u], X[v, 0], X[v, 1], cx[v],
                                       margin, queue):
                g[v] = nd
                prev[v] = u
    cnt = 0
    k = goal
    while k >= 0:
        cnt += 1
        k = prev[k]
    out = np.empty((cnt, 2))
    k = goal
    for s in range(cnt - 1, -1, -1):
        out[s, 0] = X[k, 0]
        out[s, 1] = X[k, 1]
        k = prev[k]
    return out


@njit
def _k_shorten(pad, dist, du, dv, W, margin, cpos, cside, ckind, radius, push):
    W = _k_shortcut(pad, dist, du, dv, W, margin)
    length = _k_length(W)
    for _ in range(_MAX_PASSES):
        if W.shape[0] <= 2:
            break
        W2 = _k_corner_graph(pad, dist, du, dv, W, cpos, cside, ckind, margin, radius, push)
        l2 = _k_length(W2)
        improved = length - l2 > 1e-9 * length
        W = W2
        length = l2
        if not improved:
            break
    return W


def shorten_path(field: ClearanceField, waypoints_px: ArrayLike, offset_px: ArrayLike, margin_px: float,
                 radius_px: float = 10.0) -> F64:
    """Shorten a free path of the opening object (module docstring).

    Args:
        field: clearance field of the obstacle mask.
        waypoints_px: (n, 2) path of the feature whose segments keep ``margin_px`` from the obstacles [px].
        offset_px: (2,) offset from the feature to one point of the opening object [px].
        margin_px: clearance every motion of the result keeps [px].
        radius_px: corners within this distance of the path are offered to it [px].

    Returns:
        (m, 2) waypoints with the same ends, no longer than the input, every segment keeping ``margin_px``.
    """
    W = np.ascontiguousarray(check_array(waypoints_px, "waypoints_px", shape=(None, 2)))
    o = check_array(offset_px, "offset_px", shape=(2,))
    check_positive(margin_px, "margin_px")
    if len(W) <= 2:
        return W.copy()
    cpos, cside, ckind = field.convex_corners()
    return np.asarray(_k_shorten(field.pad, field.dist_px, float(o[0]), float(o[1]), W, float(margin_px), cpos,
                                 cside, ckind, float(radius_px), 2.0 * float(margin_px)))


__all__ = ["shorten_path"]

"""Bidirectional informed RRT* for the opening object in the image, compiled with numba.

seed 000 §III-D plans the opening object with "a bidirectional RRT*" (its ref. [30]). This is that
planner written over the clearance field of :mod:`dressbot.planning.clearance`: a state check is a
lookup and a motion check a few (:func:`~dressbot.planning.clearance._k_motion_free`), all inside
compiled code, with no Python call per state.

* Two trees, rooted at the start and at the goal, grow in turns. Each iteration draws a sample
  (uniform in the box where both points of the object are in the image; once a path is known,
  uniform in the informed ellipse of its cost, Gammell et al. 2014, and samples that cannot improve
  it are skipped), steps from the growing tree's nearest node towards it by at most ``range_px``
  (halving a blocked step down to ``_MIN_STEP_PX``, as narrow corridors admit short steps only),
  takes as parent the node of least cost among the ``k_RRG log n`` nearest (as OMPL's RRTstar;
  Karaman & Frazzoli 2011) and rewires those through the new node where that is shorter (the costs
  of rewired subtrees are updated).
* The new node is then joined by a straight motion to the other tree: to its nearest node, and to
  its nodes within ``range_px`` among the ``k_RRG log n`` nearest, lowest total cost first, whenever
  that lowers the best start-goal cost (B-RRT*'s connection, Jordan & Perez 2013, as one straight
  motion, which is cheap to validate here).
* A node closer than ``_NARROW_PX`` to the obstacles adds the narrow-passage corners
  (:func:`narrow_corners`) it sees within ``NARROW_CORNER_RADIUS_PX`` as children, and those theirs:
  the free space of an opening object that straddles a finger is often a sliver under a pixel wide
  along the finger's staircase outline, which random steps almost never follow.
* The search stops after ``iterations`` iterations, or ``refine_iterations`` after the first path.

The path is then shortened (:mod:`dressbot.planning.path_shortening`). Random numbers come from a
splitmix64 stream seeded by ``seed``: a path is a deterministic function of the problem, the
settings and the seed.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.jit import njit
from dressbot.planning.clearance import _QUEUE, ClearanceField, _k_motion_free, _k_opening_clearance
from dressbot.planning.path_shortening import shorten_path

F64 = NDArray[np.float64]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_INF = math.inf
#: RRT*'s k-nearest constant in 2-D, e (1 + 1/2) (Karaman & Frazzoli 2011), times OMPL's rewire factor 1.1
K_RRG = 1.1 * math.e * 1.5
#: trees up to this size are searched by a scan of all nodes (grid rings cost more while they are sparse)
_SCAN_NODES = 256
#: the shortest step a tree takes after halving a blocked one [px]
_MIN_STEP_PX = 1.0
#: nodes closer than this to the obstacles expand to the narrow-passage corners near them [px]
_NARROW_PX = 1.0


@njit
def _k_uniform(state):
    """Next double in [0, 1) of the splitmix64 stream ``state`` (1-element uint64 array)."""
    state[0] += _GOLDEN
    z = state[0]
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit
def _k_cell(x, y, lo_u, lo_v, cell, gw, gh):
    cx = min(max(int((x - lo_u) / cell), 0), gw - 1)
    cy = min(max(int((y - lo_v) / cell), 0), gh - 1)
    return cx, cy


@njit
def _k_heap_offer(out, dout, m, k, q, d2):
    """Offer node q at squared distance d2 to the max-heap (out, dout) of the k nearest; returns its size."""
    if m < k:
        s = m
        m += 1
        while s > 0:  # sift up
            p = (s - 1) // 2
            if dout[p] >= d2:
                break
            out[s] = out[p]
            dout[s] = dout[p]
            s = p
        out[s] = q
        dout[s] = d2
        return m
    if d2 >= dout[0]:
        return m
    s = 0
    while True:  # sift down from the root
        c = 2 * s + 1
        if c >= m:
            break
        if c + 1 < m and dout[c + 1] > dout[c]:
            c += 1
        if dout[c] <= d2:
            break
        out[s] = out[c]
        dout[s] = dout[c]
        s = c
    out[s] = q
    dout[s] = d2
    return m


@njit
def _k_heap_finish(dout, m):
    """Squared distances of the heap into distances; returns the position of the nearest node."""
    best = 0
    for i in range(m):
        dout[i] = math.sqrt(dout[i])
        if dout[i] < dout[best]:
            best = i
    return best


@njit
def _k_knearest(P, head, nxt, x, y, k, lo_u, lo_v, cell, gw, gh, out, dout):
    """The ``k`` nodes of one tree nearest to (x, y) into ``out`` (distances ``dout``, in heap order).

    Searches the grid in rings outwards. Returns their count (less than ``k`` if the tree is smaller)
    and the position of the nearest among them.
    """
    cx, cy = _k_cell(x, y, lo_u, lo_v, cell, gw, gh)
    m = 0
    for ring in range(max(gw, gh) + 1):
        for gy in range(cy - ring, cy + ring + 1):
            if gy < 0 or gy >= gh:
                continue
            step = 1 if (gy == cy - ring or gy == cy + ring) else max(2 * ring, 1)
            gx = cx - ring
            while gx <= cx + ring:
                if 0 <= gx < gw:
                    q = head[gy * gw + gx]
                    while q >= 0:
                        m = _k_heap_offer(out, dout, m, k, q, (P[q, 0] - x) ** 2 + (P[q, 1] - y) ** 2)
                        q = nxt[q]
                gx += step
        if m == k and dout[0] <= (ring * cell) ** 2:
            break
    return m, _k_heap_finish(dout, m)


@njit
def _k_knearest_brute(P, n, x, y, k, out, dout):
    """:func:`_k_knearest` by a scan of all ``n`` nodes (faster while a tree is small or far away)."""
    m = 0
    for q in range(n):
        m = _k_heap_offer(out, dout, m, k, q, (P[q, 0] - x) ** 2 + (P[q, 1] - y) ** 2)
    return m, _k_heap_finish(dout, m)


@njit
def _k_knn(P, n, head, nxt, x, y, k, lo_u, lo_v, cell, gw, gh, out, dout, local):
    """k nearest nodes (and the position of the nearest among them): the grid search for ``local``
    queries of a large tree, else a scan."""
    if local and n > _SCAN_NODES // 8 or n > _SCAN_NODES:
        return _k_knearest(P, head, nxt, x, y, k, lo_u, lo_v, cell, gw, gh, out, dout)
    return _k_knearest_brute(P, n, x, y, k, out, dout)


@njit
def _k_add_child(fc, ns, ps, parent, c, p):
    parent[c] = p
    ps[c] = -1
    ns[c] = fc[p]
    if fc[p] >= 0:
        ps[fc[p]] = c
    fc[p] = c


@njit
def _k_detach(fc, ns, ps, parent, c):
    p = parent[c]
    if ps[c] >= 0:
        ns[ps[c]] = ns[c]
    else:
        fc[p] = ns[c]
    if ns[c] >= 0:
        ps[ns[c]] = ps[c]
    ns[c] = -1
    ps[c] = -1


@njit
def _k_lower_subtree(C, fc, ns, root, delta, stack):
    top = 0
    stack[top] = root
    top += 1
    while top > 0:
        top -= 1
        k = stack[top]
        C[k] -= delta
        c = fc[k]
        while c >= 0:
            stack[top] = c
            top += 1
            c = ns[c]


@njit
def _k_insert(P, C, K, parent, fc, ns, ps, nxt, head, n, x, y, cost, clr, par, lo_u, lo_v, cell, gw, gh):
    """Add a node to one tree (its arrays); returns its index."""
    i = n[0]
    P[i, 0] = x
    P[i, 1] = y
    C[i] = cost
    K[i] = clr
    fc[i] = -1
    _k_add_child(fc, ns, ps, parent, i, par)
    cx, cy = _k_cell(x, y, lo_u, lo_v, cell, gw, gh)
    nxt[i] = head[cy * gw + cx]
    head[cy * gw + cx] = i
    n[0] = i + 1
    return i


@njit
def _k_expand_corners(pad, dist, du, dv, P, C, K, parent, fc, ns, ps, nxt, head, n, i0, corners, ck, in_tree,
                      chead, cnxt, ccell, cgw, cgh, lo_u, lo_v, cell, gw, gh, margin, radius, work, queue):
    """From node i0 of one tree, add every narrow-passage corner visible within ``radius`` as a child,
    and expand from those in turn (breadth first); ``in_tree`` marks the corners already added."""
    top = 0
    work[top] = i0
    top += 1
    r2 = radius * radius
    while top > 0:
        top -= 1
        u = work[top]
        x = P[u, 0]
        y = P[u, 1]
        c0x, c0y = _k_cell(x - radius, y - radius, lo_u, lo_v, ccell, cgw, cgh)
        c1x, c1y = _k_cell(x + radius, y + radius, lo_u, lo_v, ccell, cgw, cgh)
        for gy in range(c0y, c1y + 1):
            for gx in range(c0x, c1x + 1):
                q = chead[gy * cgw + gx]
                while q >= 0:
                    if not in_tree[q]:
                        d2 = (corners[q, 0] - x) ** 2 + (corners[q, 1] - y) ** 2
                        if d2 <= r2 and _k_motion_free(pad, dist, du, dv, x, y, K[u], corners[q, 0], corners[q, 1],
                                                       ck[q], margin, queue):
                            in_tree[q] = True
                            v = _k_insert(P, C, K, parent, fc, ns, ps, nxt, head, n, corners[q, 0], corners[q, 1],
                                          C[u] + math.sqrt(d2), ck[q], u, lo_u, lo_v, cell, gw, gh)
                            work[top] = v
                            top += 1
                    q = cnxt[q]


@njit
def _k_birrt_star(pad, dist, du, dv, sx, sy, gx_, gy_, lo_u, lo_v, hi_u, hi_v, seed, iterations,
                  refine_iterations, range_px, k_rrg, margin, max_near, corners, corner_radius):
    """The search (module docstring). Returns (path (n, 2), iteration of the first path or -1, iterations run)."""
    nc = corners.shape[0]
    cap = iterations + 2 + nc
    # per-node arrays are written when a node is added (np.empty: a large budget costs no set-up time)
    P = np.empty((2, cap, 2))
    C = np.empty((2, cap))
    K = np.empty((2, cap))
    parent = np.empty((2, cap), dtype=np.int64)
    fc = np.empty((2, cap), dtype=np.int64)
    ns = np.empty((2, cap), dtype=np.int64)
    ps = np.empty((2, cap), dtype=np.int64)
    nxt = np.empty((2, cap), dtype=np.int64)
    cell = max(4.0, math.sqrt((hi_u - lo_u) * (hi_v - lo_v) / 4096.0))  # nearest-neighbour grid [px]
    gw = int((hi_u - lo_u) / cell) + 1
    gh = int((hi_v - lo_v) / cell) + 1
    head = np.full((2, gw * gh), -1, dtype=np.int64)
    n = np.zeros(2, dtype=np.int64)
    roots = np.array([[sx, sy], [gx_, gy_]])
    for t in range(2):
        P[t, 0, 0] = roots[t, 0]
        P[t, 0, 1] = roots[t, 1]
        C[t, 0] = 0.0
        parent[t, 0] = -1
        fc[t, 0] = -1
        ns[t, 0] = -1
        ps[t, 0] = -1
        nxt[t, 0] = -1
        K[t, 0] = _k_opening_clearance(pad, dist, du, dv, roots[t, 0], roots[t, 1])
        cx, cy = _k_cell(roots[t, 0], roots[t, 1], lo_u, lo_v, cell, gw, gh)
        head[t, cy * gw + cx] = 0
        n[t] = 1
    queue = np.empty((_QUEUE, 4))
    # narrow-passage corners (module docstring), bucketed for the range queries of the expansion
    ccell = max(corner_radius, 1.0)
    cgw = int((hi_u - lo_u) / ccell) + 1
    cgh = int((hi_v - lo_v) / ccell) + 1
    chead = np.full(cgw * cgh, -1, dtype=np.int64)
    cnxt = np.full(max(nc, 1), -1, dtype=np.int64)
    ck = np.empty(max(nc, 1))
    for q in range(nc):
        ck[q] = _k_opening_clearance(pad, dist, du, dv, corners[q, 0], corners[q, 1])
        cx, cy = _k_cell(corners[q, 0], corners[q, 1], lo_u, lo_v, ccell, cgw, cgh)
        cnxt[q] = chead[cy * cgw + cx]
        chead[cy * cgw + cx] = q
    in_tree = np.zeros((2, max(nc, 1)), dtype=np.bool_)
    work = np.empty(max(nc, 1) + 1, dtype=np.int64)
    for t in range(2):
        if nc > 0 and K[t, 0] < _NARROW_PX:
            _k_expand_corners(pad, dist, du, dv, P[t], C[t], K[t], parent[t], fc[t], ns[t], ps[t], nxt[t], head[t],
                              n[t:t + 1], 0, corners, ck, in_tree[t], chead, cnxt, ccell, cgw, cgh, lo_u, lo_v, cell,
                              gw, gh, margin, corner_radius, work, queue)
    near = np.empty(max_near, dtype=np.int64)
    dnear = np.empty(max_near)
    cand = np.empty(max_near)
    state = np.empty(max_near, dtype=np.int64)  # 0 unknown, 1 free, 2 blocked
    stack = np.empty(cap, dtype=np.int64)
    conn = np.empty((cap, 2), dtype=np.int64)
    conn_len = np.empty(cap)
    n_conn = 0
    best = _INF
    c_min = math.hypot(gx_ - sx, gy_ - sy)
    mx = 0.5 * (sx + gx_)
    my = 0.5 * (sy + gy_)
    cos_t = (gx_ - sx) / c_min if c_min > 0 else 1.0
    sin_t = (gy_ - sy) / c_min if c_min > 0 else 0.0
    box_area = (hi_u - lo_u) * (hi_v - lo_v)
    rng = np.array([seed], dtype=np.uint64)
    first = -1
    it = 0
    while it < iterations:
        if first >= 0 and it >= first + refine_iterations:
            break
        a = it & 1
        b = 1 - a
        it += 1
        # ---- sample
        informed = best < _INF and 0.25 * math.pi * best * math.sqrt(max(best * best - c_min * c_min, 0.0)) < box_area
        x = 0.0
        y = 0.0
        got = False
        if informed:
            ra = 0.5 * best
            rb = 0.5 * math.sqrt(max(best * best - c_min * c_min, 0.0))
            for _ in range(16):
                rr = math.sqrt(_k_uniform(rng))
                th = 2.0 * math.pi * _k_uniform(rng)
                ex = ra * rr * math.cos(th)
                ey = rb * rr * math.sin(th)
                x = mx + cos_t * ex - sin_t * ey
                y = my + sin_t * ex + cos_t * ey
                if lo_u <= x <= hi_u and lo_v <= y <= hi_v:
                    got = True
                    break
        if not got:
            x = lo_u + (hi_u - lo_u) * _k_uniform(rng)
            y = lo_v + (hi_v - lo_v) * _k_uniform(rng)
        # ---- steer from the nearest node of tree a
        Pa = P[a]
        _k_knn(Pa, n[a], head[a], nxt[a], x, y, 1, lo_u, lo_v, cell, gw, gh, near, dnear, False)
        j = near[0]
        ddx = x - Pa[j, 0]
        ddy = y - Pa[j, 1]
        d = math.hypot(ddx, ddy)
        if d < 1e-9:
            continue
        # a step of at most range_px towards the sample; if it is not free, half of it, and so on down to
        # _MIN_STEP_PX (narrow corridors admit short steps only; stopping at the obstacle instead would
        # crowd the trees against the walls)
        step = min(d, range_px)
        c_new = -1.0
        while True:
            x = Pa[j, 0] + ddx * step / d
            y = Pa[j, 1] + ddy * step / d
            c_new = _k_opening_clearance(pad, dist, du, dv, x, y)
            if c_new >= margin and _k_motion_free(pad, dist, du, dv, Pa[j, 0], Pa[j, 1], K[a, j], x, y, c_new,
                                                  margin, queue):
                break
            step *= 0.5
            if step < _MIN_STEP_PX:
                break
        if step < _MIN_STEP_PX:
            continue
        if best < _INF and math.hypot(x - sx, y - sy) + math.hypot(x - gx_, y - gy_) >= best:
            continue  # cannot improve the best path (informed pruning)
        # ---- choose the parent among the k nearest nodes (k_RRG log n, as OMPL's RRTstar)
        na = n[a]
        kn = min(max_near, int(math.ceil(k_rrg * math.log(na + 1.0))) + 1)
        m, _ = _k_knn(Pa, na, head[a], nxt[a], x, y, kn, lo_u, lo_v, cell, gw, gh, near, dnear, True)
        Ca = C[a]
        Ka = K[a]
        for q in range(m):
            cand[q] = Ca[near[q]] + dnear[q]
            state[q] = 1 if near[q] == j else 0  # the step from j was checked
        best_q = -1
        while True:  # lowest candidate cost first; check motions lazily
            q_min = -1
            c_q = _INF
            for q in range(m):
                if state[q] != 2 and cand[q] < c_q:
                    c_q = cand[q]
                    q_min = q
            if q_min < 0:
                break
            k = near[q_min]
            if state[q_min] == 1 or _k_motion_free(pad, dist, du, dv, Pa[k, 0], Pa[k, 1], Ka[k], x, y, c_new,
                                                   margin, queue):
                state[q_min] = 1
                best_q = q_min
                break
            state[q_min] = 2
        if best_q < 0:
            continue
        i_new = _k_insert(Pa, Ca, Ka, parent[a], fc[a], ns[a], ps[a], nxt[a], head[a], n[a:a + 1], x, y,
                          cand[best_q], c_new, near[best_q], lo_u, lo_v, cell, gw, gh)
        # ---- rewire the near nodes through the new one
        for q in range(m):
            k = near[q]
            new_cost = Ca[i_new] + dnear[q]
            if q == best_q or new_cost >= Ca[k] - 1e-9:
                continue
            if state[q] == 0:
                free = _k_motion_free(pad, dist, du, dv, Pa[k, 0], Pa[k, 1], Ka[k], x, y, c_new, margin, queue)
                state[q] = 1 if free else 2
            if state[q] != 1:
                continue
            _k_detach(fc[a], ns[a], ps[a], parent[a], k)
            _k_add_child(fc[a], ns[a], ps[a], parent[a], k, i_new)
            _k_lower_subtree(Ca, fc[a], ns[a], k, Ca[k] - new_cost, stack)
        if nc > 0 and c_new < _NARROW_PX:
            _k_expand_corners(pad, dist, du, dv, Pa, Ca, Ka, parent[a], fc[a], ns[a], ps[a], nxt[a], head[a],
                              n[a:a + 1], i_new, corners, ck, in_tree[a], chead, cnxt, ccell, cgw, cgh, lo_u, lo_v,
                              cell, gw, gh, margin, corner_radius, work, queue)
        # ---- connect to the other tree
        Pb = P[b]
        Cb = C[b]
        Kb = K[b]
        kb = min(max_near, int(math.ceil(k_rrg * math.log(n[b] + 1.0))) + 1)
        m, q0 = _k_knn(Pb, n[b], head[b], nxt[b], x, y, kb, lo_u, lo_v, cell, gw, gh, near, dnear, False)
        for q in range(m):  # the nearest node, and the others within the steering range
            cand[q] = Ca[i_new] + dnear[q] + Cb[near[q]] if (q == q0 or dnear[q] <= range_px) else _INF
        while True:  # the lowest total cost first; the first free motion is this node's best connection
            q_min = -1
            c_q = best - 1e-9
            for q in range(m):
                if cand[q] < c_q:
                    c_q = cand[q]
                    q_min = q
            if q_min < 0:
                break
            cand[q_min] = _INF
            k = near[q_min]
            if _k_motion_free(pad, dist, du, dv, x, y, c_new, Pb[k, 0], Pb[k, 1], Kb[k], margin, queue):
                if a == 0:
                    conn[n_conn, 0] = i_new
                    conn[n_conn, 1] = k
                else:
                    conn[n_conn, 0] = k
                    conn[n_conn, 1] = i_new
                conn_len[n_conn] = dnear[q_min]
                n_conn += 1
                best = c_q
                break
        # costs fall when subtrees are rewired: the best connection is recomputed
        for q in range(n_conn):
            tot = C[0, conn[q, 0]] + conn_len[q] + C[1, conn[q, 1]]
            if tot < best:
                best = tot
        if best < _INF and first < 0:
            first = it
    if n_conn == 0:
        return np.zeros((0, 2)), first, it
    q_best = 0
    c_best = _INF
    for q in range(n_conn):
        tot = C[0, conn[q, 0]] + conn_len[q] + C[1, conn[q, 1]]
        if tot < c_best:
            c_best = tot
            q_best = q
    cnt0 = 0
    k = conn[q_best, 0]
    while k >= 0:
        cnt0 += 1
        k = parent[0, k]
    cnt1 = 0
    k = conn[q_best, 1]
    while k >= 0:
        cnt1 += 1
        k = parent[1, k]
    path = np.empty((cnt0 + cnt1, 2))
    k = conn[q_best, 0]
    for s in range(cnt0 - 1, -1, -1):
        path[s, 0] = P[0, k, 0]
        path[s, 1] = P[0, k, 1]
        k = parent[0, k]
    k = conn[q_best, 1]
    for s in range(cnt0, cnt0 + cnt1):
        path[s, 0] = P[1, k, 0]
        path[s, 1] = P[1, k, 1]
        k = parent[1, k]
    return path, first, it


#: a corner is in a narrow passage if its clearance 1 px out along both axes is below this [px]
_NARROW_OUT_PX = 1.0
#: corners at most this far apart are joined when a tree expands through a narrow passage [px]
NARROW_CORNER_RADIUS_PX = 6.0
#: capacity of the near-node buffers (k_RRG log n stays far below it for any budget)
_MAX_NEAR = 256


class BiRRTStarResult(NamedTuple):
    """Outcome of :func:`birrt_star`.

    Attributes:
        waypoints_px: (n, 2) shortened path of the feature (empty if no path was found) [px].
        first_iteration: iteration at which the trees first met (-1: never) [-].
        iterations: iterations run [-].
    """

    waypoints_px: F64
    first_iteration: int
    iterations: int


def narrow_corners(field: ClearanceField, offset_px: F64, margin_px: float) -> F64:
    """(n, 2) corners of the opening object's obstacles that lie in narrow passages [px].

    The convex corners of both translated copies of the obstacle set (``xi + offset`` or
    ``xi - offset`` on a mask corner), moved ``1.5 margin_px`` along both axes into the free pixel
    they are seen from, where the opening object keeps ``margin_px``, and whose clearance one pixel
    further out (along both axes) is below ``_NARROW_OUT_PX``: another obstacle is near. A passage
    narrower than a pixel between two staircase boundaries is a chain of such corners, each visible
    from the next, which the trees walk corner by corner.
    """
    cpos, cside, _ = field.convex_corners()
    o = np.asarray(offset_px, dtype=float)
    X = np.concatenate([cpos - o, cpos + o])
    S = np.concatenate([cside, cside])
    at = X + 1.5 * margin_px * S
    keep = (field.opening_clearance_px(at, o) >= margin_px) & (field.opening_clearance_px(X + S, o) < _NARROW_OUT_PX)
    return np.ascontiguousarray(at[keep])


def birrt_star(field: ClearanceField, start_px: ArrayLike, goal_px: ArrayLike, offset_px: ArrayLike, *,
               iterations: int, refine_iterations: int | None, range_px: float, seed: int, margin_px: float,
               corner_radius_px: float = 10.0) -> BiRRTStarResult:
    """Plan the opening object from ``start_px`` to ``goal_px`` over ``field`` (module docstring).

    Args:
        field: clearance field of the obstacle mask.
        start_px, goal_px: (2,) feature positions (u, v) [px]; the opening object must keep
            ``margin_px`` at both.
        offset_px: (2,) offset from the feature to one point of the opening object [px].
        iterations: iteration budget of the search [-].
        refine_iterations: stop this many iterations after the first path (None: run ``iterations``).
        range_px: longest tree step [px].
        seed: seed of the sample stream (any integer).
        margin_px: clearance every motion keeps from the obstacles [px].
        corner_radius_px: obstacle corners within this distance of the path are offered to it when it
            is shortened [px].
    """
    s = check_array(start_px, "start_px", shape=(2,))
    g = check_array(goal_px, "goal_px", shape=(2,))
    o = check_array(offset_px, "offset_px", shape=(2,))
    du, dv = abs(float(o[0])), abs(float(o[1]))
    lo_u, hi_u = -0.5 + du, field.width - 0.5 - du
    lo_v, hi_v = -0.5 + dv, field.height - 0.5 - dv
    refine = iterations if refine_iterations is None else int(refine_iterations)
    path, first, n_it = _k_birrt_star(field.pad, field.dist_px, float(o[0]), float(o[1]), float(s[0]), float(s[1]),
                                      float(g[0]), float(g[1]), lo_u, lo_v, hi_u, hi_v,
                                      np.uint64(int(seed) & 0xFFFFFFFFFFFFFFFF), int(iterations), refine,
                                      float(range_px), K_RRG, float(margin_px), _MAX_NEAR,
                                      narrow_corners(field, o, margin_px), NARROW_CORNER_RADIUS_PX)
    if len(path) >= 2:
        path = shorten_path(field, path, o, margin_px, corner_radius_px)
    return BiRRTStarResult(np.asarray(path), int(first), int(n_it))


__all__ = ["K_RRG", "NARROW_CORNER_RADIUS_PX", "BiRRTStarResult", "birrt_star", "narrow_corners"]

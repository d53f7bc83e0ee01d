"""Reference geometry for the planner tests: rectangles in a mask and their exact shortest paths.

An obstacle pixel is the closed unit square around its centre; for the two-point opening object
``xi +- offset`` each rectangle of pixels becomes two boxes in feature coordinates (shifted by
``-offset`` and ``+offset``). The shortest path among boxes bends only at box corners, so a
visibility graph over the corners (plus start and goal) and Dijkstra give it exactly.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import shortest_path

from dressbot.planning.image_planner import OpeningObject, densify


def mask_of(shape, boxes):
    m = np.zeros(shape, dtype=bool)
    for r0, r1, c0, c1 in boxes:
        m[r0:r1, c0:c1] = True
    return m


def assert_valid_dense(mask, path, offset, step_px=0.02):  # path: ImagePath or (n, 2) waypoints
    """Every point of every segment, at ``step_px`` spacing, is valid for both points of the object."""
    obj = OpeningObject(mask, offset)
    pts = densify(getattr(path, "waypoints_px", path), step_px)
    bad = [p for p in pts if not obj.valid(*p)]
    assert not bad, f"{len(bad)} of {len(pts)} samples collide, first at {bad[0]}"


def segment_enters_box(p, q, box):
    """Liang-Barsky: does the segment p-q meet the open box (x0, y0, x1, y1)?"""
    x0, y0, x1, y1 = box
    d = q - p
    t0, t1 = 0.0, 1.0
    for pk, qk in ((-d[0], p[0] - x0), (d[0], x1 - p[0]), (-d[1], p[1] - y0), (d[1], y1 - p[1])):
        if abs(pk) < 1e-12:
            if qk <= 1e-9:
                return False
            continue
        t = qk / pk
        if pk < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    return t1 - t0 > 1e-9 and (t1 - t0) * float(np.linalg.norm(d)) > 1e-9


def exact_length(boxes, shape, start, goal, offset):
    """Shortest path among the rectangles for the two-point object (visibility graph over corners)."""
    H, W = shape
    o = np.asarray(offset, dtype=float)
    cboxes = []  # the rectangles in feature coordinates: pixel squares' union, shifted by -offset and +offset
    for r0, r1, c0, c1 in boxes:
        for s in (1.0, -1.0):
            cboxes.append((c0 - 0.5 - s * o[0], r0 - 0.5 - s * o[1], c1 - 0.5 - s * o[0], r1 - 0.5 - s * o[1]))
    lo = np.array([-0.5 + abs(o[0]), -0.5 + abs(o[1])])
    hi = np.array([W - 0.5 - abs(o[0]), H - 0.5 - abs(o[1])])
    nodes = [np.asarray(start, float), np.asarray(goal, float)]
    for x0, y0, x1, y1 in cboxes:
        for c in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
            c = np.array(c)
            inside_other = any(b[0] < c[0] < b[2] and b[1] < c[1] < b[3] for b in cboxes)
            if np.all(c >= lo) and np.all(c <= hi) and not inside_other:
                nodes.append(c)
    n = len(nodes)
    G = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            if not any(segment_enters_box(nodes[i], nodes[j], b) for b in cboxes):
                G[i, j] = G[j, i] = float(np.linalg.norm(nodes[i] - nodes[j]))
    return float(shortest_path(G, directed=False, indices=0)[1])


def assert_touches_at_most(mask, waypoints, offset, step_px=0.02, tol=1e-7):
    """No sample of the path puts a point of the object strictly inside an obstacle pixel or outside the
    image (a shortest path may touch obstacle corners, where the rounding validity is ambiguous)."""
    H, W = mask.shape
    o = np.asarray(offset, dtype=float)
    pts = densify(waypoints, step_px)
    for s in (1.0, -1.0):
        P = pts + s * o
        assert np.all(P >= -0.5 - tol) and np.all(P[:, 0] <= W - 0.5 + tol) and np.all(P[:, 1] <= H - 0.5 + tol)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                i = np.clip(np.round(P[:, 1]).astype(int) + di, 0, H - 1)
                j = np.clip(np.round(P[:, 0]).astype(int) + dj, 0, W - 1)
                inside = mask[i, j] & (np.abs(P[:, 0] - j) < 0.5 - tol) & (np.abs(P[:, 1] - i) < 0.5 - tol)
                k = int(np.argmax(inside))
                assert not inside.any(), f"sample {pts[k]} enters pixel ({i[k]}, {j[k]})"

"""Analytic ray casting of labelled capsules and boxes through a pinhole camera (no GL, no MuJoCo).

Every pixel ray is intersected in closed form with every primitive whose projected bounding box holds
the pixel: capsules (a cylinder plus two end spheres; a sphere is a capsule with ``a == b``) and
oriented boxes (slab test). The nearest hit gives the pixel's depth along the optical axis, the
primitive's label and a Lambert-like shade ``0.35 + 0.65 |n . r|`` of the surface normal ``n`` against
the unit ray ``r``. A numba kernel does it pixel by pixel; the numpy path (``fast=False``) computes the
same hits primitive by primitive and is the reference (tested to agree).

Frames: primitives are given in a reference frame ``W`` (the caller's world or robot frame);
``T_W_camera`` is the pose of the optical frame (z forward, x right, y down) in ``W``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array

F64 = NDArray[np.float64]

__all__ = ["Primitives", "RayCaster", "RayHits", "ray_box", "ray_capsule"]

try:  # fast path
    import numba as _numba
except ModuleNotFoundError:  # pragma: no cover
    _numba = None  # type: ignore[assignment]


class Primitives(NamedTuple):
    """Labelled primitives of one scene, frame ``W``.

    Attributes:
        capsule_a_m, capsule_b_m: (C, 3) capsule end points [m] (a sphere has a == b).
        capsule_radius_m: (C,) radii [m].
        capsule_label: (C,) labels (>= 0).
        box_p_m: (B, 3) box centres [m].
        box_R: (B, 3, 3) box orientations (columns: the half-size axes).
        box_half_m: (B, 3) half sizes [m].
        box_label: (B,) labels (>= 0).
    """

    capsule_a_m: F64
    capsule_b_m: F64
    capsule_radius_m: F64
    capsule_label: NDArray[np.int64]
    box_p_m: F64
    box_R: F64
    box_half_m: F64
    box_label: NDArray[np.int64]


class RayHits(NamedTuple):
    """Nearest hits inside the image window ``[rows, cols]``; outside it no primitive can be hit.

    Attributes:
        depth_m: (h, w) depth along the optical axis [m]; the background depth where nothing was hit.
        label: (h, w) int8 label of the primitive hit; ``background_label`` where nothing was hit.
        shade: (h, w) shade in [0.35, 1] of the hit; 1 where nothing was hit.
        rows, cols: the window in the image (empty slices when no primitive is in view).
    """

    depth_m: F64
    label: NDArray[np.int8]
    shade: F64
    rows: slice
    cols: slice


def ray_capsule(rays: F64, a: F64, b: F64, radius_m: float) -> tuple[F64, F64]:
    """Nearest hit parameter ``t`` of rays ``t * rays`` from the origin on a capsule, and the unit normals.

    Args:
        rays: (n, 3) ray directions (any length; with z = 1 in the optical frame, ``t`` is the depth).
        a, b: (3,) capsule end points, same frame [m].
        radius_m: capsule radius [m].

    Returns:
        ``t`` (n,) (inf where the ray misses or the hit is behind the origin) and normals (n, 3).
    """
    rd = rays
    ba = b - a
    oa = -a
    baba = float(ba @ ba)
    bard = rd @ ba
    baoa = float(ba @ oa)
    rdoa = rd @ oa
    oaoa = float(oa @ oa)
    rdrd = np.einsum("ij,ij->i", rd, rd)
    r = radius_m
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


def ray_box(rays: F64, centre_m: F64, R: F64, half_m: F64) -> tuple[F64, F64]:
    """Nearest hit parameter ``t`` of rays ``t * rays`` from the origin on an oriented box, and the normals.

    Args:
        rays: (n, 3) ray directions.
        centre_m: (3,) box centre [m]; R: (3, 3) box axes (columns); half_m: (3,) half sizes [m].

    Returns:
        ``t`` (n,) (inf where missed or behind the origin) and unit normals (n, 3) of the face hit.
    """
    o = -(R.T @ centre_m)  # the ray origin in the box frame
    d = rays @ R  # ray directions in the box frame (n, 3)
    h = half_m
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-h - o) / d
        t2 = (h - o) / d
    lo = np.where(np.abs(d) > 1e-12, np.minimum(t1, t2), np.where(np.abs(o) <= h, -np.inf, np.inf))
    hi = np.where(np.abs(d) > 1e-12, np.maximum(t1, t2), np.where(np.abs(o) <= h, np.inf, -np.inf))
    t_near = lo.max(axis=1)
    t_far = hi.min(axis=1)
    hit = (t_near <= t_far) & (t_near > 0)
    ax = np.argmax(lo, axis=1)
    sgn = -np.sign(d[np.arange(d.shape[0]), ax])
    nrm = R[:, ax].T * sgn[:, None]
    return np.where(hit, t_near, np.inf), nrm


def _cast_numpy(rays: F64, ends: list[tuple[F64, F64, float]], labels: NDArray[np.int64],
                boxes: list[tuple[F64, F64, F64]], box_labels: NDArray[np.int64],
                depth: F64, label: NDArray[np.int8], shade: F64) -> None:
    """Z-buffer capsules and boxes into ``depth``/``label``/``shade`` (h, w) for rays (h, w, 3), in place."""
    rd = rays.reshape(-1, 3)
    d = depth.reshape(-1)
    lab_f = label.reshape(-1)
    sh = shade.reshape(-1)
    rdn = rd / np.linalg.norm(rd, axis=1, keepdims=True)
    hits = [(ray_capsule(rd, a_c, b_c, r), lab) for (a_c, b_c, r), lab in zip(ends, labels, strict=True)]
    hits += [(ray_box(rd, c, Rb, h), lab) for (c, Rb, h), lab in zip(boxes, box_labels, strict=True)]
    for (t, nrm), lab in hits:
        closer = t < np.where(d > 0, d, np.inf)
        d[closer] = t[closer]
        lab_f[closer] = lab
        sh[closer] = 0.35 + 0.65 * np.abs(np.einsum("ij,ij->i", nrm[closer], rdn[closer]))


def _cast_kernel_py(rays, A, B, R, L, BOX, PB, RB, HB, LB, BBOX, depth, label, shade):
    """numba kernel: the same as :func:`_cast_numpy`, pixel by pixel.

    A, B (C, 3) capsule ends, R (C,) radii, L (C,) labels, BOX (C, 4) pixel boxes (u0, u1, v0, v1) in
    window coordinates outside which capsule c cannot be hit; PB (K, 3) box centres, RB (K, 3, 3) box
    axes, HB (K, 3) half sizes, LB (K,) labels, BBOX (K, 4) their pixel boxes (all in the camera frame).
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
                    hit = L[c]
                    nx, ny, nz = (t_c * rx - cx) / r, (t_c * ry - cy) / r, (t_c * rz - cz) / r
            for k in range(PB.shape[0]):
                if j < BBOX[k, 0] or j >= BBOX[k, 1] or i < BBOX[k, 2] or i >= BBOX[k, 3]:
                    continue
                # slab test in the box frame: origin o = -RB^T p, direction d = RB^T ray
                t_near = -np.inf
                t_far = np.inf
                near_axis = 0
                near_sign = 1.0
                miss = False
                for m in range(3):
                    o_m = -(RB[k, 0, m] * PB[k, 0] + RB[k, 1, m] * PB[k, 1] + RB[k, 2, m] * PB[k, 2])
                    d_m = RB[k, 0, m] * rx + RB[k, 1, m] * ry + RB[k, 2, m] * rz
                    hm = HB[k, m]
                    if abs(d_m) <= 1e-12:
                        if abs(o_m) > hm:
                            miss = True
                        continue
                    t1 = (-hm - o_m) / d_m
                    t2 = (hm - o_m) / d_m
                    lo = min(t1, t2)
                    if lo > t_near:
                        t_near = lo
                        near_axis = m
                        near_sign = -1.0 if d_m > 0 else 1.0
                    t_far = min(t_far, max(t1, t2))
                if miss or t_near > t_far or t_near <= 0 or t_near >= best:
                    continue
                best = t_near
                hit = LB[k]
                nx = near_sign * RB[k, 0, near_axis]
                ny = near_sign * RB[k, 1, near_axis]
                nz = near_sign * RB[k, 2, near_axis]
            if hit >= 0:
                depth[i, j] = best
                label[i, j] = hit
                shade[i, j] = 0.35 + 0.65 * abs(nx * rx + ny * ry + nz * rz) / np.sqrt(rdrd)


_cast_kernel = _numba.njit(cache=True, nogil=True)(_cast_kernel_py) if _numba is not None else None

#: corners of the unit cube, for the projected bounding box of a box
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)


class RayCaster:
    """Casts the pixel rays of one pinhole camera against :class:`Primitives`.

    Args:
        K: (3, 3) intrinsics [px].
        T_W_camera: (4, 4) pose of the optical frame in the primitives' frame ``W``.
        width, height: image size [px].
        fast: use the numba kernel (same hits as the numpy path, which is the fallback).
    """

    def __init__(self, K: ArrayLike, T_W_camera: ArrayLike, width: int, height: int, fast: bool = True) -> None:
        self.K = check_array(K, "K", shape=(3, 3))
        self.T_W_camera = check_array(T_W_camera, "T_W_camera", shape=(4, 4))
        self.width, self.height = int(width), int(height)
        self.fast = fast
        v, u = np.mgrid[0:self.height, 0:self.width]
        #: (H, W, 3) unnormalised ray directions in the optical frame with z = 1 (the hit parameter is the depth)
        self.rays = np.stack([(u - self.K[0, 2]) / self.K[0, 0], (v - self.K[1, 2]) / self.K[1, 1],
                              np.ones((self.height, self.width))], axis=-1)
        self._T_camera_W = np.linalg.inv(self.T_W_camera)

    def plane_depth(self, normal_W: ArrayLike, offset_m: float) -> NDArray[np.float32]:
        """(H, W) depth [m] of the plane ``n . x = offset_m`` (frame ``W``) seen from the side its normal ``n``
        points to (e.g. a floor with ``n`` up); 0 where a ray does not hit it in front of the camera."""
        n = check_array(normal_W, "normal_W", shape=(3,))
        R, p = self.T_W_camera[:3, :3], self.T_W_camera[:3, 3]
        dn = self.rays @ (R.T @ n)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (offset_m - float(n @ p)) / dn
        out: NDArray[np.float32] = np.where((dn < 0) & (t > 0), t, 0.0).astype(np.float32)
        return out

    def _pixel_box(self, pts: F64, margin_m: float) -> tuple[int, int, int, int] | None:
        """Pixel bounding box (u0, u1, v0, v1) of points (k, 3) (camera frame) grown by ``margin_m``."""
        if np.any(pts[:, 2] - margin_m <= 0.02):
            return 0, self.width, 0, self.height
        z = np.concatenate([pts[:, 2] - margin_m, pts[:, 2] + margin_m])
        x = np.concatenate([pts[:, 0], pts[:, 0]])
        y = np.concatenate([pts[:, 1], pts[:, 1]])
        u = np.concatenate([(x - margin_m) / z, (x + margin_m) / z]) * self.K[0, 0] + self.K[0, 2]
        v = np.concatenate([(y - margin_m) / z, (y + margin_m) / z]) * self.K[1, 1] + self.K[1, 2]
        u0, u1 = max(0, int(np.floor(u.min())) - 1), min(self.width, int(np.ceil(u.max())) + 2)
        v0, v1 = max(0, int(np.floor(v.min())) - 1), min(self.height, int(np.ceil(v.max())) + 2)
        if u0 >= u1 or v0 >= v1:
            return None
        return u0, u1, v0, v1

    def cast(self, primitives: Primitives, background_depth_m: NDArray[np.float32] | None = None,
             background_label: int = -1) -> RayHits:
        """Nearest hits of every pixel ray.

        Args:
            primitives: the scene, frame ``W``.
            background_depth_m: (H, W) depth behind the primitives (e.g. :meth:`plane_depth`; 0 = nothing);
                a primitive is drawn only where it is closer.
            background_label: label of pixels where no primitive was hit.

        Returns:
            The hits inside the smallest window that holds every primitive's projected bounding box.
        """
        pr = primitives
        R, t0 = self._T_camera_W[:3, :3], self._T_camera_W[:3, 3]
        ends = [(R @ pr.capsule_a_m[c] + t0, R @ pr.capsule_b_m[c] + t0, float(pr.capsule_radius_m[c]))
                for c in range(pr.capsule_radius_m.shape[0])]
        boxes = [(R @ pr.box_p_m[k] + t0, R @ pr.box_R[k], np.asarray(pr.box_half_m[k], dtype=float))
                 for k in range(pr.box_half_m.shape[0])]
        cap_px = [self._pixel_box(np.array([a, b]), r) for a, b, r in ends]
        box_px = [self._pixel_box(c + (_CORNERS * h) @ Rb.T, 0.0) for c, Rb, h in boxes]
        keep_c = [i for i, bx in enumerate(cap_px) if bx is not None]
        keep_b = [i for i, bx in enumerate(box_px) if bx is not None]
        live = [bx for bx in (*cap_px, *box_px) if bx is not None]
        if not live:
            return RayHits(np.zeros((0, 0)), np.zeros((0, 0), np.int8), np.ones((0, 0)), slice(0, 0), slice(0, 0))
        U0, U1 = min(b[0] for b in live), max(b[1] for b in live)
        V0, V1 = min(b[2] for b in live), max(b[3] for b in live)
        if background_depth_m is None:
            d_win = np.zeros((V1 - V0, U1 - U0))
        else:
            d_win = background_depth_m[V0:V1, U0:U1].astype(np.float64)
        l_win = np.full(d_win.shape, background_label, dtype=np.int8)
        s_win = np.ones(d_win.shape)
        rays = self.rays[V0:V1, U0:U1]
        off = np.array([U0, U0, V0, V0])
        if self.fast and _cast_kernel is not None:
            A = np.array([ends[i][0] for i in keep_c]).reshape(-1, 3)
            B = np.array([ends[i][1] for i in keep_c]).reshape(-1, 3)
            CB = np.array([cap_px[i] for i in keep_c], dtype=np.int64).reshape(-1, 4) - off
            PB = np.array([boxes[i][0] for i in keep_b]).reshape(-1, 3)
            RB = np.array([boxes[i][1] for i in keep_b]).reshape(-1, 3, 3)
            HB = np.array([boxes[i][2] for i in keep_b]).reshape(-1, 3)
            BB = np.array([box_px[i] for i in keep_b], dtype=np.int64).reshape(-1, 4) - off
            _cast_kernel(rays, A, B, np.array([ends[i][2] for i in keep_c], dtype=float),
                         pr.capsule_label[keep_c], CB, PB, RB, HB, pr.box_label[keep_b], BB, d_win, l_win, s_win)
        else:
            _cast_numpy(rays, [ends[i] for i in keep_c], pr.capsule_label[keep_c], [boxes[i] for i in keep_b],
                        pr.box_label[keep_b], d_win, l_win, s_win)
        return RayHits(d_win, l_win, s_win, slice(V0, V1), slice(U0, U1))

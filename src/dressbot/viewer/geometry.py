"""Triangle meshes of MuJoCo geom primitives, in the geom's own frame (pure numpy, no viewer needed).

Every function returns ``(vertices (n, 3) float32 [m], faces (m, 3) uint32)`` with outward-facing,
counter-clockwise triangles. Shapes follow MuJoCo's ``geom_size`` conventions: capsules and cylinders
lie along the local z axis with ``size = (radius, half_length)``, boxes have half-sizes, ellipsoids radii.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

Mesh = tuple[NDArray[np.float32], NDArray[np.uint32]]

#: half-size used for an infinite MuJoCo plane (``size[0] == 0``) [m]
INFINITE_PLANE_HALF_M = 2.0


def _grid_faces(n_rings: int, n_seg: int, offset: int = 0) -> NDArray[np.uint32]:
    """Faces of a (n_rings, n_seg) lattice of vertices closed around the segment direction."""
    faces = []
    for i in range(n_rings - 1):
        for j in range(n_seg):
            a = offset + i * n_seg + j
            b = offset + i * n_seg + (j + 1) % n_seg
            c = offset + (i + 1) * n_seg + j
            d = offset + (i + 1) * n_seg + (j + 1) % n_seg
            faces.append((a, b, d))
            faces.append((a, d, c))
    return np.asarray(faces, dtype=np.uint32).reshape(-1, 3)


def _revolve(profile_rz: NDArray[np.float64], n_seg: int) -> Mesh:
    """Surface of revolution about z of a profile ``(k, 2)`` of (radius, z), from bottom to top.

    The profile must start and end on the axis (radius 0), so the surface is closed.
    """
    phi = np.linspace(0.0, 2.0 * np.pi, n_seg, endpoint=False)
    inner = profile_rz[1:-1]
    ring = np.stack(
        [
            inner[:, :1] * np.cos(phi)[None, :],
            inner[:, :1] * np.sin(phi)[None, :],
            np.repeat(inner[:, 1:2], n_seg, axis=1),
        ],
        axis=-1,
    ).reshape(-1, 3)
    bottom = np.array([[0.0, 0.0, profile_rz[0, 1]]])
    top = np.array([[0.0, 0.0, profile_rz[-1, 1]]])
    verts = np.vstack([ring, bottom, top])
    n_rings = inner.shape[0]
    faces = [_grid_faces(n_rings, n_seg)]
    ib, it = n_rings * n_seg, n_rings * n_seg + 1
    last = (n_rings - 1) * n_seg
    cap_b = [(ib, (j + 1) % n_seg, j) for j in range(n_seg)]
    cap_t = [(it, last + j, last + (j + 1) % n_seg) for j in range(n_seg)]
    faces.append(np.asarray(cap_b + cap_t, dtype=np.uint32))
    return verts.astype(np.float32), np.vstack(faces).astype(np.uint32)


def sphere_mesh(radius_m: float, n_seg: int = 20) -> Mesh:
    """UV sphere of ``radius_m`` centred at the origin."""
    theta = np.linspace(-np.pi / 2, np.pi / 2, n_seg // 2 + 1)
    prof = np.stack([radius_m * np.cos(theta), radius_m * np.sin(theta)], axis=1)
    prof[0, 0] = prof[-1, 0] = 0.0
    return _revolve(prof, n_seg)


def capsule_mesh(radius_m: float, half_length_m: float, n_seg: int = 20) -> Mesh:
    """Capsule along z: a cylinder of half-length ``half_length_m`` with hemispherical ends."""
    k = max(2, n_seg // 4)
    th = np.linspace(-np.pi / 2, 0.0, k + 1)
    low = np.stack([radius_m * np.cos(th), -half_length_m + radius_m * np.sin(th)], axis=1)
    high = np.stack([radius_m * np.cos(-th[::-1]), half_length_m + radius_m * np.sin(-th[::-1])], axis=1)
    prof = np.vstack([low, high])
    prof[0, 0] = prof[-1, 0] = 0.0
    return _revolve(prof, n_seg)


def cylinder_mesh(radius_m: float, half_length_m: float, n_seg: int = 20) -> Mesh:
    """Closed cylinder along z, centred at the origin."""
    h = half_length_m
    prof = np.array([[0.0, -h], [radius_m, -h], [radius_m, h], [0.0, h]])
    return _revolve(prof, n_seg)


def box_mesh(half_sizes_m: NDArray[np.float64] | tuple[float, float, float]) -> Mesh:
    """Axis-aligned box with half-sizes ``(hx, hy, hz)``."""
    hx, hy, hz = (float(v) for v in half_sizes_m)
    corners = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    # corner index = 4*ix + 2*iy + iz
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [(a, b, c) for a, b, c, _ in quads] + [(a, c, d) for a, _, c, d in quads]
    return corners.astype(np.float32), np.asarray(faces, dtype=np.uint32)


def plane_mesh(half_x_m: float, half_y_m: float) -> Mesh:
    """Rectangle in the local xy plane facing +z."""
    v = np.array(
        [[-half_x_m, -half_y_m, 0], [half_x_m, -half_y_m, 0], [half_x_m, half_y_m, 0], [-half_x_m, half_y_m, 0]]
    )
    return v.astype(np.float32), np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)


def geom_mesh(model: mujoco.MjModel, geom_id: int) -> Mesh | None:
    """Mesh of geom ``geom_id`` in its own frame, or None for types not drawn (height fields, SDFs)."""
    t = int(model.geom_type[geom_id])
    size = np.asarray(model.geom_size[geom_id], dtype=np.float64)
    G = mujoco.mjtGeom
    if t == G.mjGEOM_SPHERE:
        return sphere_mesh(size[0])
    if t == G.mjGEOM_CAPSULE:
        return capsule_mesh(size[0], size[1])
    if t == G.mjGEOM_CYLINDER:
        return cylinder_mesh(size[0], size[1])
    if t == G.mjGEOM_BOX:
        return box_mesh(size)
    if t == G.mjGEOM_ELLIPSOID:
        v, f = sphere_mesh(1.0)
        return (v * size[None, :].astype(np.float32)).astype(np.float32), f
    if t == G.mjGEOM_PLANE:
        hx = size[0] if size[0] > 0 else INFINITE_PLANE_HALF_M
        hy = size[1] if size[1] > 0 else INFINITE_PLANE_HALF_M
        return plane_mesh(hx, hy)
    if t == G.mjGEOM_MESH:
        mid = int(model.geom_dataid[geom_id])
        v0, nv = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        f0, nf = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        verts = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float32)
        faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32)
        return verts, faces
    return None


def geom_rgba(model: mujoco.MjModel, geom_id: int) -> NDArray[np.float64]:
    """Colour of a geom in [0, 1]: its material's colour when it has one, else ``geom_rgba``."""
    mat = int(model.geom_matid[geom_id])
    if mat >= 0:
        return np.asarray(model.mat_rgba[mat], dtype=np.float64)
    return np.asarray(model.geom_rgba[geom_id], dtype=np.float64)

"""The 3-D part of the viewer: MuJoCo geoms and capsule proxies (garment components, body parts) in viser."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressbot.core.transforms import quat_from_matrix
from dressbot.viewer.geometry import cylinder_mesh, geom_mesh, geom_rgba, sphere_mesh

#: MuJoCo geom groups drawn (the groups MuJoCo's own viewer shows by default)
VISIBLE_GROUPS: tuple[int, ...] = (0, 1, 2)


def _rgb255(rgba: Sequence[float] | NDArray[np.float64]) -> tuple[int, int, int]:
    return (int(round(255 * rgba[0])), int(round(255 * rgba[1])), int(round(255 * rgba[2])))


class MujocoScene:
    """Draws the geoms of a MuJoCo model and poses them from ``qpos`` (forward kinematics only).

    One viser frame per body (``/mujoco/<body>``) holds that body's geoms at their local poses; an update
    runs ``mj_kinematics`` on a private ``MjData`` and moves the body frames.

    Args:
        server: a ``viser.ViserServer``.
        model: the MuJoCo model.
        groups: geom groups to draw.
    """

    def __init__(self, server: Any, model: mujoco.MjModel, groups: Sequence[int] = VISIBLE_GROUPS) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self._frames: dict[int, Any] = {}
        self.has_plane = False
        scene = server.scene
        for g in range(model.ngeom):
            if int(model.geom_group[g]) not in groups:
                continue
            rgba = geom_rgba(model, g)
            if rgba[3] <= 0.0:
                continue
            mesh = geom_mesh(model, g)
            if mesh is None:
                continue
            self.has_plane |= int(model.geom_type[g]) == mujoco.mjtGeom.mjGEOM_PLANE
            b = int(model.geom_bodyid[g])
            if b not in self._frames:
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                self._frames[b] = scene.add_frame(f"/mujoco/{name}", show_axes=False)
            verts, faces = mesh
            gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            scene.add_mesh_simple(
                f"{self._frames[b].name}/{gname}",
                verts,
                faces,
                color=_rgb255(rgba),
                opacity=None if rgba[3] >= 1.0 else float(rgba[3]),
                flat_shading=int(model.geom_type[g]) == mujoco.mjtGeom.mjGEOM_BOX,
                position=tuple(float(v) for v in model.geom_pos[g]),
                wxyz=tuple(float(v) for v in model.geom_quat[g]),
            )
        self._ids = np.array(sorted(self._frames), dtype=int)
        self._sent = np.full((len(self._ids), 7), np.inf)
        self.set_qpos(self.data.qpos)

    @property
    def n_drawn_bodies(self) -> int:
        return len(self._frames)

    def set_qpos(self, qpos: NDArray[np.float64], mocap_pos: NDArray[np.float64] | None = None,
                 mocap_quat: NDArray[np.float64] | None = None) -> None:
        """Pose the scene from generalised positions ``qpos`` (nq,) and, when given, the mocap bodies'
        poses ``mocap_pos`` (M, 3) [m] and ``mocap_quat`` (M, 4) (w, x, y, z)."""
        self.data.qpos[:] = qpos
        if mocap_pos is not None and mocap_quat is not None and self.model.nmocap:
            self.data.mocap_pos[:] = mocap_pos
            self.data.mocap_quat[:] = mocap_quat
        mujoco.mj_kinematics(self.model, self.data)
        ids = self._ids
        pose = np.hstack([self.data.xpos[ids], self.data.xquat[ids]])
        moved = np.any(np.abs(pose - self._sent) > 1e-7, axis=1)  # only bodies that moved are sent
        for k in np.flatnonzero(moved):
            frame = self._frames[int(ids[k])]
            frame.position = tuple(float(v) for v in pose[k, :3])
            frame.wxyz = tuple(float(v) for v in pose[k, 3:])
        self._sent[moved] = pose[moved]

    def set_bodies_visible(self, body_ids: Sequence[int], visible: bool) -> None:
        """Show or hide the drawn geoms of these bodies (e.g. to find the robot's pixels in a screenshot)."""
        for b in body_ids:
            if int(b) in self._frames:
                self._frames[int(b)].visible = bool(visible)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned bounds (lower (3,), upper (3,)) of the drawn bodies' origins at the current pose [m]."""
        if not self._frames:
            return np.zeros(3), np.zeros(3)
        p = self.data.xpos[list(self._frames)]
        return p.min(axis=0), p.max(axis=0)


class SegmentLayer:
    """Capsules from a to b with radius r, e.g. garment tubes (base opening to tip) or body proxies.

    Each is a frame whose z axis points from a to b, holding a unit-length cylinder scaled to (r, r, L)
    and two unit spheres scaled to r at the ends, so an update only moves and scales existing nodes.
    """

    def __init__(self, server: Any, names: Sequence[str], rgba: Sequence[Sequence[float]]) -> None:
        scene = server.scene
        self._nodes: dict[str, tuple[Any, Any, Any, Any]] = {}
        cyl_v, cyl_f = cylinder_mesh(1.0, 0.5)
        sph_v, sph_f = sphere_mesh(1.0, 16)
        for name, col in zip(names, rgba, strict=True):
            root = f"/proxies/{name.replace('/', '_')}"
            frame = scene.add_frame(root, show_axes=False, visible=False)
            color = _rgb255(col)
            opacity = None if col[3] >= 1.0 else float(col[3])
            cyl = scene.add_mesh_simple(f"{root}/body", cyl_v, cyl_f, color=color, opacity=opacity)
            end_a = scene.add_mesh_simple(f"{root}/a", sph_v, sph_f, color=color, opacity=opacity)
            end_b = scene.add_mesh_simple(f"{root}/b", sph_v, sph_f, color=color, opacity=opacity)
            self._nodes[name] = (frame, cyl, end_a, end_b)

    def set(self, name: str, a: NDArray[np.float64] | None, b: NDArray[np.float64] | None, radius_m: float) -> None:
        """Show segment ``name`` from ``a`` (3,) to ``b`` (3,) [m]; ``a=None`` hides it."""
        frame, cyl, end_a, end_b = self._nodes[name]
        if a is None or b is None:
            frame.visible = False
            return
        axis = np.asarray(b, float) - np.asarray(a, float)
        length = float(np.linalg.norm(axis))
        R = _frame_with_z(axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0]))
        r = float(radius_m)
        frame.position = tuple(float(v) for v in 0.5 * (np.asarray(a) + np.asarray(b)))
        frame.wxyz = tuple(float(v) for v in quat_from_matrix(R))
        cyl.scale = (r, r, max(length, 1e-6))
        end_a.position, end_b.position = (0.0, 0.0, -0.5 * length), (0.0, 0.0, 0.5 * length)
        end_a.scale = end_b.scale = r
        frame.visible = True


def _frame_with_z(z: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation matrix (3, 3) whose third column is the unit vector ``z``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


__all__ = ["VISIBLE_GROUPS", "MujocoScene", "SegmentLayer"]

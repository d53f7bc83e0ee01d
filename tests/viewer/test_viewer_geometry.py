"""Geom meshes: closed, outward-facing, with the volumes and extents of the MuJoCo shapes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dressbot.robots import get_robot
from dressbot.viewer import geometry as g


def _volume(mesh: g.Mesh) -> float:
    v, f = mesh
    v = v.astype(np.float64)
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6.0)


def _closed(mesh: g.Mesh) -> bool:
    _, f = mesh
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    fwd = {tuple(e) for e in edges.tolist()}
    return len(fwd) == len(edges) and all((b, a) in fwd for a, b in fwd)  # each edge once each way


@pytest.mark.parametrize(
    ("mesh", "volume"),
    [
        (g.sphere_mesh(0.1, 64), 4 / 3 * np.pi * 0.1**3),
        (g.capsule_mesh(0.05, 0.2, 64), np.pi * 0.05**2 * 0.4 + 4 / 3 * np.pi * 0.05**3),
        (g.cylinder_mesh(0.05, 0.2, 64), np.pi * 0.05**2 * 0.4),
        (g.box_mesh((0.1, 0.2, 0.3)), 8 * 0.1 * 0.2 * 0.3),
    ],
)
def test_meshes_are_closed_outward_and_have_the_shape_volume(mesh: g.Mesh, volume: float) -> None:
    assert _closed(mesh)
    assert _volume(mesh) == pytest.approx(volume, rel=0.01)  # positive: faces point outwards


def test_capsule_extent_along_z() -> None:
    v, _ = g.capsule_mesh(0.05, 0.2)
    assert v[:, 2].min() == pytest.approx(-0.25) and v[:, 2].max() == pytest.approx(0.25)
    assert np.linalg.norm(v[:, :2], axis=1).max() == pytest.approx(0.05, rel=1e-6)


def test_every_baxter_geom_has_a_mesh_and_colour() -> None:
    model = mujoco.MjModel.from_xml_string(get_robot("baxter").mjcf())
    for gid in range(model.ngeom):
        mesh = g.geom_mesh(model, gid)
        assert mesh is not None and mesh[0].shape[1] == 3 and mesh[1].max() < mesh[0].shape[0]
        rgba = g.geom_rgba(model, gid)
        assert rgba.shape == (4,) and np.all((0 <= rgba) & (rgba <= 1))


def test_plane_and_mesh_geoms() -> None:
    xml = """<mujoco><asset><mesh name="tet" vertex="0 0 0  1 0 0  0 1 0  0 0 1"/></asset>
    <worldbody><geom type="plane" size="0 0 1"/><geom type="mesh" mesh="tet"/>
    <geom type="ellipsoid" size="0.1 0.2 0.3"/></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    plane = g.geom_mesh(model, 0)
    assert plane is not None and np.abs(plane[0][:, 0]).max() == g.INFINITE_PLANE_HALF_M
    tet = g.geom_mesh(model, 1)
    assert tet is not None and tet[1].shape == (4, 3)
    assert abs(_volume(tet)) == pytest.approx(1 / 6, rel=1e-5)
    ell = g.geom_mesh(model, 2)
    assert ell is not None and ell[0][:, 2].max() == pytest.approx(0.3, rel=1e-6)

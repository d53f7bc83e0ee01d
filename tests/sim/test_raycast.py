"""The analytic ray caster against brute-force ray marching, closed forms, and its own reference path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.sim.camera import intrinsics_from_fovy
from dressbot.sim.raycast import Primitives, RayCaster, ray_box, ray_capsule

#: ray-marching step [m]; a marched hit lies within one step after the exact one
STEP_M = 1e-3


def _segment_point_distance(p, a, b):
    ab = b - a
    s = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0) if ab @ ab > 0 else np.zeros(len(p))
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def _march(ray, inside, t_max=3.0):
    """First t (multiple of STEP_M) with ``inside(t * ray)``, or inf."""
    t = np.arange(0.0, t_max, STEP_M)
    hit = inside(t[:, None] * ray)
    return float(t[np.argmax(hit)]) if hit.any() else math.inf


def _random_rays(rng, n, towards):
    """n unit rays from the origin: half random in a +-22 deg cone about z, half at ``towards`` (3,) +- 0.1 m."""
    d = np.column_stack([rng.uniform(-0.4, 0.4, n), rng.uniform(-0.4, 0.4, n), np.ones(n)])
    d[: n // 2] = towards + rng.normal(0.0, 0.1, (n // 2, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("seed", range(5))
def test_ray_capsule_matches_ray_marching(seed):
    rng = np.random.default_rng(seed)
    a = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(0.8, 1.2)])
    b = a + rng.normal(0.0, 0.15, 3) * [1, 1, 0.5]
    r = float(rng.uniform(0.03, 0.08))
    rays = _random_rays(rng, 400, 0.5 * (a + b))
    t, nrm = ray_capsule(rays, a, b, r)
    checked = 0
    for ray, ti, ni in zip(rays, t, nrm, strict=True):
        d_min = _segment_point_distance(np.arange(0, 3, STEP_M)[:, None] * ray, a, b).min()
        if abs(d_min - r) < 2 * STEP_M:
            continue  # grazing rays: marching cannot decide
        tm = _march(ray, lambda p: _segment_point_distance(p, a, b) <= r)
        if math.isinf(tm):
            assert math.isinf(ti)
            continue
        checked += 1
        assert tm - STEP_M <= ti <= tm + 1e-12
        hit = ti * ray
        assert _segment_point_distance(hit[None], a, b)[0] == pytest.approx(r, abs=1e-9)  # on the surface
        assert np.linalg.norm(ni) == pytest.approx(1.0, abs=1e-9) and ni @ ray < 0  # outward, facing the ray
    assert checked > 20


@pytest.mark.parametrize("seed", range(5))
def test_ray_box_matches_ray_marching(seed):
    rng = np.random.default_rng(10 + seed)
    c = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(0.9, 1.1)])
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    R = q * np.sign(np.linalg.det(q))
    h = rng.uniform(0.03, 0.15, 3)
    rays = _random_rays(rng, 400, c)
    t, nrm = ray_box(rays, c, R, h)

    def inside(p, margin=0.0):
        return np.all(np.abs((p - c) @ R) <= h + margin, axis=1)

    checked = 0
    for ray, ti, ni in zip(rays, t, nrm, strict=True):
        pts = np.arange(0, 3, STEP_M)[:, None] * ray
        if inside(pts, STEP_M).any() != inside(pts, -STEP_M).any():
            continue  # grazing an edge
        tm = _march(ray, inside)
        if math.isinf(tm):
            assert math.isinf(ti)
            continue
        checked += 1
        assert tm - STEP_M <= ti <= tm + 1e-12
        local = np.abs(R.T @ (ti * ray - c))
        assert np.max(local / h) == pytest.approx(1.0, abs=1e-9)  # on a face
        assert abs(ni @ ray) > 0 and ni @ ray < 0 and np.isclose(np.max(np.abs(R.T @ ni)), 1.0)
    assert checked > 20


def _camera():
    K = intrinsics_from_fovy(45.0, 160, 120)
    return RayCaster(K, np.eye(4), 160, 120, fast=True), K


def _scene(rng, n_caps=5, n_boxes=3):
    a = np.column_stack([rng.uniform(-0.3, 0.3, n_caps), rng.uniform(-0.2, 0.2, n_caps), rng.uniform(0.8, 1.5, n_caps)])
    b = a + rng.normal(0, 0.15, (n_caps, 3))
    b[0] = a[0]  # a sphere
    boxes = np.column_stack([rng.uniform(-0.3, 0.3, n_boxes), rng.uniform(-0.2, 0.2, n_boxes),
                             rng.uniform(0.9, 1.6, n_boxes)])
    Rs = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n_boxes)])
    return Primitives(a, b, rng.uniform(0.02, 0.07, n_caps), np.arange(n_caps), boxes, Rs,
                      rng.uniform(0.03, 0.1, (n_boxes, 3)), np.arange(n_caps, n_caps + n_boxes))


@pytest.mark.parametrize("seed", range(3))
def test_caster_equals_a_full_image_z_buffer_and_both_paths_agree(seed):
    """The window and the per-primitive pixel boxes cut no hit: the same labels as casting every pixel
    against every primitive; the numba kernel and the numpy path give the same image."""
    caster, _ = _camera()
    pr = _scene(np.random.default_rng(seed))
    rays = caster.rays.reshape(-1, 3)
    best = np.full(len(rays), np.inf)
    lab = np.full(len(rays), -1)
    for i in range(len(pr.capsule_radius_m)):
        t, _ = ray_capsule(rays, pr.capsule_a_m[i], pr.capsule_b_m[i], float(pr.capsule_radius_m[i]))
        closer = t < best
        best[closer], lab[closer] = t[closer], pr.capsule_label[i]
    for k in range(len(pr.box_half_m)):
        t, _ = ray_box(rays, pr.box_p_m[k], pr.box_R[k], pr.box_half_m[k])
        closer = t < best
        best[closer], lab[closer] = t[closer], pr.box_label[k]
    full_label = lab.reshape(caster.height, caster.width)
    full_depth = best.reshape(caster.height, caster.width)
    images = []
    for fast in (True, False):
        caster.fast = fast
        hits = caster.cast(pr)
        label = np.full((caster.height, caster.width), -1)
        depth = np.full((caster.height, caster.width), np.inf)
        label[hits.rows, hits.cols] = hits.label
        d = np.where(hits.label >= 0, hits.depth_m, np.inf)
        depth[hits.rows, hits.cols] = d
        images.append((label, depth, hits.shade))
        assert (label == full_label).mean() > 0.9999
        both = (label >= 0) & (full_label >= 0)
        np.testing.assert_allclose(depth[both], full_depth[both], rtol=1e-9)
        assert np.all((hits.shade >= 0.35 - 1e-12) & (hits.shade <= 1.0 + 1e-12))
    np.testing.assert_array_equal(images[0][0], images[1][0])
    np.testing.assert_allclose(images[0][1], images[1][1], rtol=1e-9)
    np.testing.assert_allclose(images[0][2], images[1][2], atol=1e-9)


def test_sphere_and_plane_depth_closed_form():
    caster, K = _camera()
    centre = np.array([0.0, 0.0, 1.0])
    pr = Primitives(centre[None], centre[None], np.array([0.1]), np.array([4]), np.zeros((0, 3)), np.zeros((0, 3, 3)),
                    np.zeros((0, 3)), np.zeros(0, np.int64))
    hits = caster.cast(pr)
    label = np.full((caster.height, caster.width), -1)
    label[hits.rows, hits.cols] = hits.label
    # the sphere's silhouette is a disc of radius f r / sqrt(d^2 - r^2) pixels
    expect = math.pi * (K[0, 0] * 0.1 / math.sqrt(1.0 - 0.1**2)) ** 2
    assert (label == 4).sum() == pytest.approx(expect, rel=0.03)
    h, w = caster.height // 2, caster.width // 2
    assert hits.depth_m[h - hits.rows.start, w - hits.cols.start] == pytest.approx(0.9, abs=1e-3)
    # a plane 2 m in front (optical z = 2, normal towards the camera): depth 2 at every pixel
    plane = caster.plane_depth((0.0, 0.0, -1.0), -2.0)
    np.testing.assert_allclose(plane, 2.0, rtol=1e-6)
    # seen from behind (normal away from the camera) it is not drawn
    assert not caster.plane_depth((0.0, 0.0, 1.0), 2.0).any()


def test_nothing_in_view_gives_an_empty_window():
    caster, _ = _camera()
    aside = np.array([[5.0, 0.0, 1.0]])  # in front of the camera, far outside its field of view
    pr = Primitives(aside, aside, np.array([0.1]), np.array([0]), np.zeros((0, 3)), np.zeros((0, 3, 3)),
                    np.zeros((0, 3)), np.zeros(0, np.int64))
    hits = caster.cast(pr)
    assert hits.depth_m.size == 0 and hits.rows == slice(0, 0)

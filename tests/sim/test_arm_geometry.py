"""Segment and arm-link distances against brute-force sampling, and the link polylines against a world."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.core.geometry import segment_distance, segment_distances
from dressbot.sim import SceneBuilder
from dressbot.sim.arm_geometry import ArmLinkDistance, polyline_distance

#: samples per segment of the brute-force distance; its error is at most half a sample spacing per segment
N_SAMPLES = 801


def _brute(p0, p1, q0, q1, n=N_SAMPLES):
    s = np.linspace(0.0, 1.0, n)[:, None]
    P = p0 + s * (p1 - p0)
    Q = q0 + s * (q1 - q0)
    d = np.linalg.norm(P[:, None] - Q[None], axis=2)
    bound = 0.5 * (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / (n - 1)
    return float(d.min()), bound


def _cases(rng):
    for _ in range(40):
        yield tuple(rng.normal(0.0, 0.3, (4, 3)))
    p0, p1 = rng.normal(0, 0.3, (2, 3))
    off = rng.normal(0, 0.1, 3)
    yield p0, p1, p0 + off + 0.3 * (p1 - p0), p1 + off + 0.5 * (p1 - p0)  # parallel, overlapping
    yield p0, p1, p1 + 0.2 * (p1 - p0), p1 + 0.6 * (p1 - p0)  # collinear, apart
    yield p0, p0, p1, p1 + off  # a point and a segment
    yield p0, p0, p1, p1  # two points


def test_segment_distance_matches_brute_force():
    for p0, p1, q0, q1 in _cases(np.random.default_rng(0)):
        d = float(segment_distances(p0, p1, q0, q1))
        ref, bound = _brute(p0, p1, q0, q1)
        assert d <= ref + 1e-12  # exact minimum: never above a sampled pair
        assert ref - d <= bound + 1e-12
        assert d == pytest.approx(float(segment_distances(q0, q1, p0, p1)), abs=1e-12)  # symmetric
        # the batched form agrees with the scalar one (which is accurate to a few eps at every angle)
        assert d == pytest.approx(segment_distance(p0, p1, q0, q1), abs=1e-9)


def test_segment_distance_reference_values_and_broadcasting():
    z = np.zeros(3)
    x = np.array([1.0, 0, 0])
    assert segment_distances(z, x, [0.5, 1.0, 0], [0.5, 2.0, 0]) == pytest.approx(1.0)  # T: end to interior
    assert segment_distances(z, x, [0.5, -1.0, 1.0], [0.5, 1.0, 1.0]) == pytest.approx(1.0)  # crossing, 1 m above
    assert segment_distances(z, x, [2.0, 0, 0], [3.0, 0, 0]) == pytest.approx(1.0)  # collinear
    P0 = np.zeros((4, 1, 3))
    out = segment_distances(P0, P0 + x, np.zeros((1, 5, 3)) + [0, 2.0, 0], np.zeros((1, 5, 3)) + [1, 2.0, 0])
    assert out.shape == (4, 5) and np.allclose(out, 2.0)


def test_polyline_distance_is_the_smallest_segment_pair():
    rng = np.random.default_rng(1)
    P, Q = rng.normal(0, 0.3, (5, 3)), rng.normal(0, 0.3, (4, 3))
    pairs = [float(segment_distances(P[i], P[i + 1], Q[j], Q[j + 1])) for i in range(4) for j in range(3)]
    assert polyline_distance(P, Q) == pytest.approx(min(pairs), abs=1e-15)
    with pytest.raises(InputError, match="2 points"):
        polyline_distance(P[:1], Q)


@pytest.fixture(scope="module")
def baxter_world():
    w = SceneBuilder().add_robot("baxter", pos=(0.0, 0.0, 0.93)).build()
    yield w
    w.close()


#: the link polyline of seed 003's arm-distance check, by body name (upper elbow outwards)
LINK_BODIES = ("e0_link", "e1_link", "w0_link", "w1_link", "w2_link", "hand", "gripper_tip")


def test_link_points_are_the_world_bodies_in_the_base_frame(baxter_world):
    links = ArmLinkDistance("baxter", first_link=2)
    rng = np.random.default_rng(2)
    for _ in range(3):
        q = {}
        for name in ("left", "right"):
            lim = baxter_world.arm(name).limits
            q[name] = rng.uniform(lim.lower_rad, lim.upper_rad)
            baxter_world.arm(name).set_q(q[name])
        pts = links.link_points(q)
        for name in ("left", "right"):
            world = np.array([baxter_world.data.body(f"{name}_{b}").xpos for b in LINK_BODIES])
            np.testing.assert_allclose(pts[name], world - [0.0, 0.0, 0.93], atol=1e-12)


def test_arm_distance_matches_brute_force_over_all_links():
    links = ArmLinkDistance("baxter", first_link=2)
    rng = np.random.default_rng(3)
    lim = links.description.arms["left"].joints
    lo, hi = np.array([j.lower_rad for j in lim]), np.array([j.upper_rad for j in lim])
    for _ in range(5):
        q = {"left": rng.uniform(lo, hi), "right": rng.uniform(lo, hi)}
        d = links.distance(q)
        pts = links.link_points(q)
        L, R = pts["left"], pts["right"]
        best, bound = np.inf, 0.0
        for i in range(len(L) - 1):
            for j in range(len(R) - 1):
                ref, b = _brute(L[i], L[i + 1], R[j], R[j + 1], n=401)
                best, bound = min(best, ref), max(bound, b)  # the error bound of any pair holds
        assert d <= best + 1e-12
        assert best - d <= bound + 1e-12


def test_one_armed_robot_and_bad_input_rejected():
    with pytest.raises(InputError, match="two"):
        ArmLinkDistance("wam")
    with pytest.raises(InputError, match="first_link"):
        ArmLinkDistance("baxter", first_link=7)
    with pytest.raises(InputError, match="no arm"):
        ArmLinkDistance("baxter").distance({"middle": np.zeros(7)})

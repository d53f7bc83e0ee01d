"""The opening-over-tip rule of ``garments.tube`` against an exact rigid-ring computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.geometry import BodyCapsule
from dressbot.garments.tube import opening_at_tip, ring_clears_capsule, ring_enters_tip

# a finger-sized capsule along -x (tip at the origin, base 60 mm away), radius 9.5 mm
CAP = BodyCapsule("finger", (0.06, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0095)


def _passes_exactly(centre, normal, radius_m, cap, n=2000):
    """A rigid ring passes over the capsule when it is moved along the axis iff every generator line of the
    capsule's cylinder (axis-parallel lines on its surface) pierces the ring's disk strictly inside the
    rim: intersect each of ``n`` generators with the ring's plane and measure its distance from the
    centre (independent of the rule's ellipse-in-the-cross-section formulation)."""
    a = cap.axis
    e1 = np.cross(a, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    phi = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    q = cap.tip_array + cap.radius_m * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2))
    nn = normal / np.linalg.norm(normal)
    denom = float(a @ nn)
    if abs(denom) < 1e-12:
        return False
    t = ((centre - q) @ nn) / denom
    hit = q + t[:, None] * a
    return bool(np.all(np.linalg.norm(hit - centre, axis=1) < radius_m))


def _ring(offset_m, tilt_rad, tilt_dir):
    """Centre at the tip plane offset laterally by offset_m (3,), normal tilted from the axis about tilt_dir."""
    a = CAP.axis
    t = np.asarray(tilt_dir, float)
    t = t - (t @ a) * a
    t /= np.linalg.norm(t)
    normal = math.cos(tilt_rad) * a + math.sin(tilt_rad) * t
    return CAP.tip_array + np.asarray(offset_m, float), normal


def test_an_untilted_rigid_ring_passes_only_within_r_minus_rho():
    r = 0.0105
    for off in (0.0, 0.0009, 0.00099, 0.00101, 0.002, 0.0095, r):
        c, n = _ring([0.0, off, 0.0], 0.0, [0, 1, 0])
        assert ring_clears_capsule(c, n, r, CAP) == (off < r - CAP.radius_m), off
    # the old rule accepted a centre up to r off the axis: a ring 9 mm off a 9.5 mm finger does not pass
    c, n = _ring([0.0, 0.009, 0.0], 0.0, [0, 1, 0])
    assert not ring_clears_capsule(c, n, r, CAP)


def test_the_compliance_adds_its_stretch_to_the_ring_radius():
    r, comp = 0.0100, 0.003
    for off in (0.0030, 0.0034, 0.0036, 0.004):
        c, n = _ring([0.0, 0.0, off], 0.0, [0, 1, 0])
        assert ring_clears_capsule(c, n, r, CAP, comp) == (off < r + comp - CAP.radius_m), off
        assert ring_clears_capsule(c, n, r, CAP, comp) == ring_clears_capsule(c, n, r + comp, CAP)


@pytest.mark.parametrize("seed", range(4))
def test_the_rule_agrees_with_the_exact_rigid_ring_for_random_tilted_rings(seed):
    rng = np.random.default_rng(seed)
    positives = negatives = 0
    for _ in range(250):
        r = float(rng.uniform(0.0096, 0.016))
        off = rng.normal(0.0, 0.003, size=3)
        tilt = float(rng.uniform(0.0, math.radians(50)))
        c, n = _ring(off, tilt, rng.normal(size=3))
        rule = ring_clears_capsule(c, n, r, CAP)
        exact = _passes_exactly(c, n, r, CAP)
        positives += exact
        negatives += not exact
        if rule != exact:
            # only the two samplings (720 ellipse points, 2000 generators) can disagree, and each is exact
            # to well under 1e-6 m: the ring must then be grazing, so 2 um of radius flips the rule
            assert ring_clears_capsule(c, n, r + 2e-6, CAP) != ring_clears_capsule(c, n, r - 2e-6, CAP)
    assert positives >= 20 and negatives >= 20


def test_a_tilt_shrinks_the_opening_across_by_cos_a():
    # on the axis, a ring of radius r clears a capsule of radius rho iff r cos a > rho
    r = 0.012
    a_limit = math.acos(CAP.radius_m / r)
    for a in (a_limit - 0.01, a_limit + 0.01):
        c, n = _ring([0.0, 0.0, 0.0], a, [0, 1, 0])
        assert ring_clears_capsule(c, n, r, CAP) == (a < a_limit) == _passes_exactly(c, n, r, CAP)


def test_entry_needs_the_ring_near_the_tip():
    c, n = _ring([0.0, 0.0, 0.0], 0.0, [0, 1, 0])
    assert ring_enters_tip(c, n, 0.011, CAP)
    far = c + 0.03 * (-CAP.axis)  # 30 mm beyond the tip, outside the first ring radius
    assert not ring_enters_tip(far, n, 0.011, CAP)


def test_an_opening_that_misses_catches_only_within_the_band_then_slides_past():
    r, c, b = 0.01, 0.005, 0.0016
    entry, catch = r + c - CAP.radius_m, r + c + b - CAP.radius_m  # untilted: 5.5 and 7.1 mm off the axis
    for off, want in ((0.0, "entered"), (entry - 1e-5, "entered"), (entry + 1e-5, "caught"),
                      (catch - 1e-5, "caught"), (catch + 1e-5, "slid_off"), (r + c + CAP.radius_m - 1e-4, "slid_off")):
        cen, n = _ring([0.0, off, 0.0], 0.0, [0, 1, 0])
        assert opening_at_tip(cen, n, r, CAP, c, b) == want, off
    # no band: a ring that does not pass slides past (the rim never holds on the tip)
    cen, n = _ring([0.0, entry + 1e-4, 0.0], 0.0, [0, 1, 0])
    assert opening_at_tip(cen, n, r, CAP, c, 0.0) == "slid_off"
    # a tilt about the offset's normal shrinks the projected opening across: the catch limit moves in
    off = catch - 5e-4
    assert opening_at_tip(*_ring([0.0, off, 0.0], 0.0, [0, 1, 0]), r, CAP, c, b) == "caught"
    assert opening_at_tip(*_ring([0.0, off, 0.0], math.radians(25.0), [0, 1, 0]), r, CAP, c, b) == "slid_off"

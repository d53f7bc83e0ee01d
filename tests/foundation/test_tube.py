"""Invariants of the shared tube-on-capsule mechanics (dressbot.garments.tube)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dressbot.garments.tube import BodyCapsule, TubeParams, capstan_factor, fit_normal_force, slide_opening

FINGER = BodyCapsule("index", base=(0.0, 0.0, 0.0), tip=(0.08, 0.0, 0.0), radius_m=0.009)
TUBE = TubeParams(rest_radius_m=0.008, rest_length_m=0.07, hoop_stiffness_n_per_m2=4000.0,
                  axial_stiffness_n_per_m=400.0, friction_coefficient=0.5)


def test_capstan_factor_grows_with_angle():
    angles = np.linspace(0, np.pi, 20)
    f = [capstan_factor(0.4, a) for a in angles]
    assert f[0] == 1.0 and all(b > a for a, b in zip(f, f[1:], strict=False))


def test_fit_force_zero_when_loose_and_grows_with_contact():
    loose = TubeParams(0.012, 0.07, 4000.0, 400.0, 0.5)
    assert fit_normal_force(loose, 0.009, 0.05) == 0.0
    assert fit_normal_force(TUBE, 0.009, 0.02) < fit_normal_force(TUBE, 0.009, 0.04)


@settings(max_examples=60, deadline=None)
@given(depth=st.floats(0.0, 0.08), pull=st.floats(-0.05, 0.05), lateral=st.floats(-0.02, 0.02))
def test_friction_opposes_sliding_and_depth_stays_in_range(depth, pull, lateral):
    # grasp point along the axis direction (towards the base) by `pull` from the ring
    g = FINGER.point_at_depth(depth + pull) + np.array([0.0, lateral, 0.0])
    r = slide_opening(TUBE, FINGER, depth, g)
    if pull > 0:
        assert r.depth_m >= depth - 1e-12  # pulling towards the base never moves it tipwards
        # the garment pulls the gripper back (towards the tip): axial force component <= 0 along a
        assert float(r.force_on_gripper_n @ FINGER.axis) <= 1e-9
    if pull < 0:
        assert r.depth_m <= depth + 1e-12
    assert r.depth_m <= FINGER.length_m + 1e-12
    if not r.slid_off:
        assert r.depth_m >= 0.0


def test_misalignment_raises_required_force():
    g_aligned = FINGER.point_at_depth(0.05)
    g_tilted = g_aligned + np.array([0.0, 0.03, 0.0])
    a = slide_opening(TUBE, FINGER, 0.04, g_aligned)
    b = slide_opening(TUBE, FINGER, 0.04, g_tilted)
    assert b.angle_rad > a.angle_rad and b.required_force_n > a.required_force_n


def test_capsule_surface_distance_against_closed_form():
    from dressbot.core.geometry import BodyCapsule

    cap = BodyCapsule("c", (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), 0.01)  # tip at the origin, base 10 cm up z
    pts = np.array([[0.03, 0.0, 0.05], [0.0, 0.0, 0.05], [0.0, 0.0, -0.02], [0.0, 0.04, 0.13]])
    expected = [0.02, -0.01, 0.01, 0.05 - 0.01]
    assert np.allclose(cap.surface_distance_m(pts), expected)

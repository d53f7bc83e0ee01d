"""The pointing simulator (tasks/shoe/gesture.py) against hand computations (issue 16 item 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.hri.pointing import pointing_target
from dressbot.tasks.shoe.gesture import ArmGeometry, eye_position, point_gesture, ray_plane

# A person with known anthropometry: shoulder at the origin, eye 0.3 m above it, upper arm 0.30 m,
# forearm 0.30 m, hand 0.15 m (arm 0.75 m); target on the plane z = -0.6 m, 1.2 m ahead.
S = np.array([0.0, 0.0, 0.0])
Y = np.array([0.0, 0.0, 0.3])
T = np.array([1.2, 0.0, -0.6])
H = -0.6


def test_straight_arm_eye_fingertip_error_matches_hand_computation() -> None:
    # By hand: u = unit(T - Y) = (0.8, 0, -0.6). Fingertip F = Y + t u with |F - S| = 0.75:
    # t^2 + 2 t (u.Y) + |Y|^2 - 0.75^2 = t^2 - 0.36 t - 0.4725 = 0 -> t = (0.36 + sqrt(2.0196)) / 2.
    t = (0.36 + math.sqrt(2.0196)) / 2
    f = np.array([0.8 * t, 0.0, 0.3 - 0.6 * t])
    # straight arm: elbow and wrist on S -> F; the forearm ray meets z = -0.6 at S + (0.6 / -f_z) F
    hit_x = f[0] * (-0.6 / f[2])
    arm = ArmGeometry(0.30, 0.30, 0.15, reach_fraction=1.0, eye_weight=1.0)
    g = point_gesture(Y, S, T, arm)
    np.testing.assert_allclose(g.fingertip, f, atol=1e-9)
    np.testing.assert_allclose(g.elbow, 0.30 * f / np.linalg.norm(f), atol=1e-9)
    np.testing.assert_allclose(g.wrist, 0.60 * f / np.linalg.norm(f), atol=1e-9)
    p_t = pointing_target(g.elbow, g.wrist, H)  # what the robot reads, eq. (2)
    assert p_t[0] == pytest.approx(hit_x, abs=1e-9)
    assert p_t[0] - T[0] == pytest.approx(0.6243, abs=1e-3)  # the overshoot: 0.62 m beyond the target
    assert p_t[1] == pytest.approx(0.0, abs=1e-12)


def test_whole_arm_pointing_with_straight_arm_has_no_error() -> None:
    arm = ArmGeometry(0.30, 0.30, 0.15, reach_fraction=1.0, eye_weight=0.0)
    g = point_gesture(Y, S, T, arm)
    np.testing.assert_allclose(pointing_target(g.elbow, g.wrist, H), T, atol=1e-9)


def test_bent_arm_segments_and_hanging_elbow() -> None:
    arm = ArmGeometry(0.30, 0.30, 0.15, reach_fraction=0.9, eye_weight=1.0)
    g = point_gesture(Y, S, T, arm)
    assert np.linalg.norm(g.fingertip - S) == pytest.approx(0.675, abs=1e-9)
    assert np.linalg.norm(g.elbow - S) == pytest.approx(0.30, abs=1e-9)
    assert np.linalg.norm(g.fingertip - g.elbow) == pytest.approx(0.45, abs=1e-9)
    assert np.linalg.norm(g.wrist - g.elbow) == pytest.approx(0.30, abs=1e-9)
    # elbow angle from the law of cosines: cos(a) = (0.3^2 + 0.675^2 - 0.45^2) / (2 0.3 0.675)
    cos_al = (0.09 + 0.675**2 - 0.45**2) / (2 * 0.3 * 0.675)
    e_axis = g.fingertip / np.linalg.norm(g.fingertip)
    assert float(g.elbow @ e_axis) / 0.30 == pytest.approx(cos_al, abs=1e-9)
    # the elbow hangs: below the shoulder-fingertip line, in the vertical plane through it (y = 0 here)
    assert g.elbow[1] == pytest.approx(0.0, abs=1e-12)
    line_z_at_elbow_x = e_axis[2] / e_axis[0] * g.elbow[0]
    assert g.elbow[2] < line_z_at_elbow_x - 0.05


def test_scatter_turns_the_aim() -> None:
    arm = ArmGeometry(0.30, 0.30, 0.15, reach_fraction=1.0, eye_weight=0.0)
    g = point_gesture(Y, S, T, arm, d_azimuth_rad=math.radians(5.0))
    hit = ray_plane(g.elbow, g.wrist, H)
    assert hit is not None
    # whole-arm pointing from the shoulder: the hit turns by exactly 5 deg about the vertical through S
    assert math.degrees(math.atan2(hit[1], hit[0])) == pytest.approx(5.0, abs=1e-9)
    assert math.hypot(hit[0], hit[1]) == pytest.approx(1.2, abs=1e-9)


def test_eye_position_from_the_head() -> None:
    # head centre at (1, 0, 1.5), facing -x, right = +y, radius 0.1, stature 1.8, right eye:
    # centre + 0.8 * 0.1 forward + 0.0315 right + 0.009 * 1.8 up
    e = eye_position([1.0, 0.0, 1.5], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.1, 1.8, "right")
    np.testing.assert_allclose(e, [0.92, 0.0315, 1.5162], atol=1e-12)
    left = eye_position([1.0, 0.0, 1.5], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.1, 1.8, "left")
    assert left[1] == pytest.approx(-0.0315)


def test_impossible_reach_is_an_error() -> None:
    with pytest.raises(InputError):
        point_gesture(Y, S, T, ArmGeometry(0.30, 0.30, 0.15, reach_fraction=1.2))
    with pytest.raises(InputError):
        point_gesture(Y, S, T, ArmGeometry(0.30, 0.30, 0.15, reach_fraction=0.9, eye_weight=1.5))

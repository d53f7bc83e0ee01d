"""Pointing eqs. (1)-(3), the angle of eqs. (5)-(6), the calibration correction (8)-(10) and posture."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dressbot.core.errors import PerceptionError
from dressbot.hri.pointing import (
    closest_shoe,
    corrected_target,
    estimate_pointing,
    planar_angle,
    pointing_target,
    shoe_angle,
    user_angle,
)
from dressbot.hri.posture import PostureRecognizer, is_leg_extended, leg_extension_m

SHOES = {"blue": (0.6, -0.3, 0.1), "red": (0.6, -0.1, 0.1), "green": (0.6, 0.1, 0.1), "yellow": (0.6, 0.3, 0.1)}


def test_target_lies_on_the_plane_and_on_the_line() -> None:
    p_e, p_w, h = np.array([1.2, 0.0, 0.7]), np.array([1.05, -0.05, 0.6]), 0.1
    p_t = pointing_target(p_e, p_w, h)
    assert p_t[2] == pytest.approx(h)
    lam = (h - p_e[2]) / (p_w[2] - p_e[2])
    np.testing.assert_allclose(p_t, p_e + lam * (p_w - p_e), atol=1e-12)  # eq. (1) with z = h


@given(st.sampled_from(list(SHOES)), st.floats(0.3, 0.9), st.floats(0.1, 0.5))
def test_pointing_through_a_shoe_selects_it(color: str, frac: float, h_elbow: float) -> None:
    p_s = np.array(SHOES[color])
    p_e = np.array([1.3, 0.05, 0.1 + h_elbow + 0.2])
    p_w = p_e + frac * 0.3 * (p_s - p_e) / np.linalg.norm(p_s - p_e)
    est = estimate_pointing(p_e, p_w, 0.1, SHOES)
    np.testing.assert_allclose(est.p_t, p_s, atol=1e-9)
    assert est.shoe == color
    np.testing.assert_allclose(est.p_t_corrected, est.p_t, atol=1e-9)  # A = 1, B = 0: no correction


def test_away_from_plane_is_a_perception_error() -> None:
    with pytest.raises(PerceptionError):
        pointing_target((1, 0, 0.7), (0.9, 0, 0.8), 0.1)  # pointing up
    with pytest.raises(PerceptionError):
        pointing_target((1, 0, 0.7), (0.9, 0, 0.7), 0.1)  # horizontal
    with pytest.raises(PerceptionError):
        closest_shoe((0, 0, 0.1), {})


@given(st.floats(-5, 5), st.floats(-5, 5))
def test_planar_angle_equals_atan2(x: float, y: float) -> None:
    expect = math.atan2(y, x) if (x, y) != (0.0, 0.0) else 0.0
    got = planar_angle(x, y)
    assert -math.pi - 1e-12 <= got <= math.pi
    # equal as angles: +pi and -pi are the same direction (atan2(-0.0, -1) = -pi, eq. (5) gives +pi)
    assert math.remainder(got - expect, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_planar_angle_axes() -> None:
    assert planar_angle(0.0, 2.0) == pytest.approx(math.pi / 2)  # eq. (6)
    assert planar_angle(0.0, -2.0) == pytest.approx(-math.pi / 2)
    assert planar_angle(-1.0, 0.0) == pytest.approx(math.pi)


def test_corrected_target_rotates_about_the_elbow_at_the_same_distance() -> None:
    p_e, p_t = np.array([1.0, 0.2, 0.6]), np.array([0.5, 0.2, 0.1])
    p_c = corrected_target(p_e, p_t, math.pi - 0.1, 0.1)
    assert math.hypot(*(p_c - p_e)[:2]) == pytest.approx(0.5)
    assert planar_angle(*(p_c - p_e)[:2]) == pytest.approx(math.pi - 0.1)


def test_angles_of_user_and_shoe() -> None:
    assert user_angle((1, 0, 0.5), (0.9, 0.1, 0.4)) == pytest.approx(3 * math.pi / 4)
    assert shoe_angle((1, 0, 0.5), (1, -1, 0.1)) == pytest.approx(-math.pi / 2)


def _leg(knee_angle_rad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seated leg in the robot frame: femur along -x from hip, shank rotated by the knee flexion."""
    hip, knee = np.array([1.4, -0.1, 0.45]), np.array([1.0, -0.1, 0.45])
    # flexion 90 deg: shank straight down; 0 deg: straight along the femur
    shank = 0.42 * np.array([-math.cos(knee_angle_rad), 0.0, -math.sin(knee_angle_rad)])
    return hip, knee, knee + shank


def test_posture_threshold_is_five_centimetres() -> None:
    # extension e = 0.42 cos(flexion); extended iff e > 0.05 m
    flex_at_threshold = math.acos(0.05 / 0.42)
    assert leg_extension_m(*_leg(math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
    assert not is_leg_extended(*_leg(flex_at_threshold + 0.01))
    assert is_leg_extended(*_leg(flex_at_threshold - 0.01))
    assert is_leg_extended(*_leg(0.3))


def test_posture_recognizer_events() -> None:
    rec = PostureRecognizer()  # a change must hold for 3 frames (0.3 s at 10 Hz)
    assert rec.update(*_leg(math.pi / 2)) is None
    assert rec.update(*_leg(0.4)) is None and rec.update(*_leg(0.4)) is None
    assert rec.update(*_leg(0.4)) == "extended"
    assert rec.update(*_leg(0.4)) is None
    assert rec.update(None, None, None) is None  # untracked frame keeps the decision
    assert rec.extended
    assert rec.update(*_leg(1.5)) is None  # a single withdrawn frame (noise) is not enough
    assert rec.update(*_leg(0.4)) is None
    assert [rec.update(*_leg(1.5)) for _ in range(3)] == [None, None, "withdrawn"]

"""Foot-in-shoe geometry (tasks/shoe/shoe_fit.py, issue 16 item 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.shoe.shoe_fit import (
    COMPLIANCE_M,
    LENGTH_ALLOWANCE_M,
    OPENING_FRACTION,
    RIBBON_HANG_M,
    WIDTH_ALLOWANCE_M,
    FitOutcome,
    Shoe,
    capsule_inside,
    centre_over_opening,
    hanging_shoe_rim_world,
    insert_foot,
    through_opening,
)

FOOT_L, FOOT_R = 0.24, 0.04  # heel->toe segment and radius of a foot capsule [m]


def shoe() -> Shoe:
    return Shoe.for_foot(FOOT_L, FOOT_R)


def test_shoe_is_the_capsule_plus_allowances() -> None:
    s = shoe()
    assert s.length_m == pytest.approx(0.24 + 0.08 + LENGTH_ALLOWANCE_M)
    assert s.width_m == pytest.approx(0.08 + WIDTH_ALLOWANCE_M)
    assert s.opening_length_m == pytest.approx(OPENING_FRACTION * s.length_m)
    with pytest.raises(InputError):
        Shoe.for_foot(0.0, 0.04)


def test_capsule_inside_the_interior() -> None:
    s = shoe()
    heel = np.array([FOOT_R, 0.0, FOOT_R])
    toe = heel + [FOOT_L, 0.0, 0.0]
    assert capsule_inside(heel, toe, FOOT_R, s)
    # lateral room: (width / 2 - r) + slack = 0.01 + 0.005 m; 1 mm more and the toe is outside
    room = s.width_m / 2 - FOOT_R + COMPLIANCE_M
    assert capsule_inside(heel + [0, room - 1e-4, 0], toe + [0, room - 1e-4, 0], FOOT_R, s)
    assert not capsule_inside(heel + [0, room + 1e-3, 0], toe + [0, room + 1e-3, 0], FOOT_R, s)
    # a foot longer than the interior does not fit
    assert not capsule_inside(heel, heel + [s.length_m, 0, 0], FOOT_R, s)


def test_centred_insertion_puts_the_shoe_on() -> None:
    assert insert_foot(shoe(), FOOT_L, FOOT_R, (0.0, 0.0), 0.0) is FitOutcome.ON


def test_missing_the_opening_of_a_rigidly_held_shoe_drops_it() -> None:
    s = shoe()
    lateral = s.width_m / 2 - FOOT_R + COMPLIANCE_M  # 0.015 m
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, lateral - 1e-4), 0.0, hanging=False) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, lateral + 1e-3), 0.0, hanging=False) is FitOutcome.DROPPED
    # along the shoe: the toe must cross between r and opening - r (+ slack) of the rim
    along = s.opening_length_m / 2 - FOOT_R + COMPLIANCE_M
    assert insert_foot(s, FOOT_L, FOOT_R, (along - 1e-4, 0.0), 0.0, hanging=False) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (along + 1e-3, 0.0), 0.0, hanging=False) is FitOutcome.DROPPED
    assert not through_opening(-0.01, 0.0, FOOT_R, s)


def test_a_hanging_shoe_is_pushed_aside_while_the_toe_centre_is_over_the_opening() -> None:
    s = shoe()
    # interior width 0.10 m: the toe's centre may cross up to 0.05 m off the centre line (the rim gives),
    # where a rigidly held shoe allows 0.015 m
    half = s.width_m / 2
    assert half == pytest.approx(0.05)
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, 0.03), 0.0) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, 0.03), 0.0, hanging=False) is FitOutcome.DROPPED
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, -(half - 1e-4)), 0.0) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, half + 1e-3), 0.0) is FitOutcome.DROPPED  # lands on the wall
    # along the shoe: the centre between the heel wall (x = 0) and the vamp (x = opening length)
    assert insert_foot(s, FOOT_L, FOOT_R, (s.opening_length_m / 2 - 1e-4, 0.0), 0.0) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (s.opening_length_m / 2 + 1e-3, 0.0), 0.0) is FitOutcome.DROPPED
    assert insert_foot(s, FOOT_L, FOOT_R, (-s.opening_length_m / 2 - 1e-3, 0.0), 0.0) is FitOutcome.DROPPED
    assert centre_over_opening(0.0, 0.0, s) and not centre_over_opening(-1e-3, 0.0, s)


def test_a_skew_foot_goes_through_the_opening_but_does_not_fit() -> None:
    s = shoe()
    # heel displaced laterally by L sin(yaw); room 0.015 m -> yaw > asin(0.015 / 0.24) = 3.6 deg fails
    limit = math.asin((s.width_m / 2 - FOOT_R + COMPLIANCE_M) / FOOT_L)
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, 0.0), 0.9 * limit) is FitOutcome.ON
    assert insert_foot(s, FOOT_L, FOOT_R, (0.0, 0.0), 1.1 * limit) is FitOutcome.NOT_ON


def test_the_shoe_hangs_half_a_ribbon_below_the_grasp() -> None:
    np.testing.assert_allclose(hanging_shoe_rim_world(np.array([0.3, 0.2, 1.0])), [0.3, 0.2, 1.0 - RIBBON_HANG_M])

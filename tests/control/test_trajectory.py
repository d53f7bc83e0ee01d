"""control.trajectory: the minimum-jerk profile (one implementation for every task)."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.trajectory import minimum_jerk, minimum_jerk_rate


def test_minimum_jerk_boundary_conditions_and_symmetry():
    u = np.linspace(0.0, 1.0, 1001)
    s = minimum_jerk(u)
    assert s[0] == 0.0 and s[-1] == 1.0
    assert np.all(np.diff(s) > 0)
    # s(1 - u) = 1 - s(u): a sum of terms <= 10 rounded at that size (~10 eps)
    np.testing.assert_allclose(minimum_jerk(1.0 - u), 1.0 - s, atol=64 * np.finfo(float).eps)
    assert minimum_jerk(0.5) == pytest.approx(0.5, abs=1e-15)
    # clamped outside [0, 1]
    np.testing.assert_array_equal(minimum_jerk(np.array([-0.5, 1.5])), [0.0, 1.0])


def test_minimum_jerk_rate_is_the_derivative_with_zero_end_velocity_and_acceleration():
    u = np.linspace(0.0, 1.0, 20001)
    h = u[1] - u[0]
    s = minimum_jerk(u)
    # central differences of a quintic: error h^2 |s'''| / 6 <= h^2 * 60 / 6 = 2.5e-8 at h = 5e-5
    np.testing.assert_allclose(np.gradient(s, h)[1:-1], minimum_jerk_rate(u)[1:-1], atol=1e-7)
    assert minimum_jerk_rate(0.0) == 0.0 and minimum_jerk_rate(1.0) == 0.0
    assert float(np.max(minimum_jerk_rate(u))) == pytest.approx(1.875, abs=1e-12)  # at u = 1/2
    acc = np.gradient(minimum_jerk_rate(u), h)
    assert abs(acc[0]) < 1e-2 and abs(acc[-1]) < 1e-2  # one-sided differences: O(h) at the ends
    assert minimum_jerk_rate(1.2) == 0.0 and minimum_jerk_rate(-0.1) == 0.0


def test_scalar_and_array_give_the_same_numbers():
    u = np.random.default_rng(0).uniform(0, 1, 50)
    arr = minimum_jerk(u)
    assert isinstance(minimum_jerk(float(u[0])), float)
    np.testing.assert_array_equal(arr, [minimum_jerk(float(x)) for x in u])

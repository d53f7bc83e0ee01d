"""Horn absolute orientation and point picking."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError, PerceptionError
from dressbot.core.transforms import matrix_from_rpy
from dressbot.perception.calibration import absolute_orientation
from dressbot.perception.point_picking import deproject, pick_point, project


def test_recovers_known_transform_exactly_on_noise_free_points():
    rng = np.random.default_rng(0)
    R = matrix_from_rpy([0.3, -1.1, 2.5])
    t = np.array([0.4, -0.2, 1.3])
    P = rng.uniform(-1, 1, size=(8, 3))
    Q = P @ R.T + t
    cal = absolute_orientation(P, Q)
    np.testing.assert_allclose(cal.T_robot_camera[:3, :3], R, atol=1e-12)
    np.testing.assert_allclose(cal.T_robot_camera[:3, 3], t, atol=1e-12)
    assert cal.rms_m < 1e-12
    np.testing.assert_allclose(cal.apply(P), Q, atol=1e-12)


def test_three_points_and_scale():
    R = matrix_from_rpy([0.0, 0.0, np.pi / 2])
    P = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    Q = 2.0 * P @ R.T + 1.0
    cal = absolute_orientation(P, Q, estimate_scale=True)
    assert cal.scale == pytest.approx(2.0)
    np.testing.assert_allclose(cal.T_robot_camera[:3, :3], R, atol=1e-12)


def test_residual_reflects_noise():
    rng = np.random.default_rng(1)
    P = rng.uniform(-1, 1, size=(50, 3))
    Q = P + rng.normal(0, 0.01, size=P.shape)
    cal = absolute_orientation(P, Q)
    assert 0.005 < cal.rms_m < 0.02  # ~ sqrt(3 - 6/n) * sigma


@pytest.mark.parametrize(
    ("P", "msg"),
    [
        (np.array([[0.0, 0, 0], [1, 0, 0]]), "at least 3"),
        (np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]), "collinear"),
        (np.zeros((4, 3)), "collinear or coincident"),
    ],
)
def test_refuses_degenerate_point_sets(P, msg):
    with pytest.raises(InputError, match=msg):
        absolute_orientation(P, P)


def test_project_deproject_round_trip():
    K = np.array([[365.0, 0, 256], [0, 365.0, 212], [0, 0, 1]])
    P = np.array([[0.1, -0.2, 1.5], [-0.3, 0.05, 0.8]])
    uv, z = project(K, P)
    np.testing.assert_allclose(deproject(K, uv, z), P, atol=1e-12)


def test_pick_point_uses_nearest_valid_depth():
    K = np.array([[100.0, 0, 5], [0, 100.0, 5], [0, 0, 1]])
    D = np.zeros((11, 11))
    D[5, 7] = 2.0
    picked = pick_point(D, K, [5, 5], search_radius_px=3)
    np.testing.assert_allclose(picked.uv_px, [7, 5])
    # atol: the zero component has no relative scale (rtol alone would demand an exact 0.0)
    np.testing.assert_allclose(picked.p_camera, [0.04, 0.0, 2.0], atol=1e-12)
    with pytest.raises(PerceptionError, match="no valid depth"):
        pick_point(D, K, [0, 0], search_radius_px=2)
    with pytest.raises(PerceptionError, match="outside"):
        pick_point(D, K, [20, 5])

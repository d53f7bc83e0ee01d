"""core.geometry.segment_distance against brute-force dense sampling, including parallel and degenerate cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.geometry import segment_distance

N_SAMPLES = 401  # per segment: 401^2 pairs


def _dense(a0, a1, b0, b1) -> tuple[float, float]:
    """Smallest distance over a grid of both parameters, and the grid's resolution bound.

    The true closest pair (s*, t*) has a grid pair within h/2 in each parameter (h = 1 / (N - 1)), so the
    grid minimum exceeds the true distance by at most (|a1 - a0| + |b1 - b0|) h / 2.
    """
    a0, a1, b0, b1 = (np.asarray(v, dtype=float) for v in (a0, a1, b0, b1))
    s = np.linspace(0.0, 1.0, N_SAMPLES)
    P = a0 + s[:, None] * (a1 - a0)
    Q = b0 + s[:, None] * (b1 - b0)
    grid_min = float(np.min(np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)))
    h = 1.0 / (N_SAMPLES - 1)
    return grid_min, (np.linalg.norm(a1 - a0) + np.linalg.norm(b1 - b0)) * h / 2


def _check(a0, a1, b0, b1) -> float:
    got = segment_distance(a0, a1, b0, b1)
    grid_min, resolution = _dense(a0, a1, b0, b1)
    # both sides round coordinates of size <= 2 a few times: 16 eps * 2 (the grid minimum is exact where
    # the closest pair lies on the grid, as in the parallel cases, so there the check is sharp)
    slack = 32 * np.finfo(float).eps
    assert got <= grid_min + slack
    assert got >= grid_min - resolution - slack
    # symmetric in the two segments and in each segment's direction
    for args in ((b0, b1, a0, a1), (a1, a0, b0, b1), (a0, a1, b1, b0)):
        assert segment_distance(*args) == pytest.approx(got, abs=2 * slack)
    return got


@pytest.mark.parametrize("dim", [2, 3])
def test_random_segments_match_dense_sampling(dim):
    rng = np.random.default_rng(dim)
    for _ in range(40):
        a0, a1, b0, b1 = rng.uniform(-1, 1, (4, dim))
        _check(a0, a1, b0, b1)


def test_reference_values():
    z = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    assert _check(z, x, [0.5, 1.0, 0], [0.5, 2.0, 0]) == pytest.approx(1.0, abs=1e-15)  # T shape
    assert _check(z, x, [0.5, -1.0, 1.0], [0.5, 1.0, 1.0]) == pytest.approx(1.0, abs=1e-15)  # skew lines
    assert _check(z, x, [2.0, 0, 0], [3.0, 0, 0]) == pytest.approx(1.0, abs=1e-15)  # collinear, apart
    assert _check(z, x, [0.5, -1.0, 0], [0.5, 1.0, 0]) == 0.0  # crossing


def test_parallel_and_nearly_parallel_segments():
    z = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    assert _check(z, x, [0.3, 0.2, 0.0], [0.8, 0.2, 0.0]) == pytest.approx(0.2, abs=1e-15)  # overlapping
    assert _check(z, x, [0.7, 0.0, 0.3], [1.9, 0.0, 0.3]) == pytest.approx(0.3, abs=1e-15)  # partly
    assert _check(z, x, [1.4, 0.0, 0.3], [1.9, 0.0, 0.3]) == pytest.approx(0.5, abs=1e-15)  # beyond the end
    assert _check(z, x, [-1.0, 0.1, 0.0], [-0.2, 0.1, 0.0]) == pytest.approx(np.hypot(0.2, 0.1), abs=1e-15)
    assert _check(z, x, [0.2, 0.0, 0.0], [0.6, 0.0, 0.0]) == 0.0  # collinear, one inside the other
    # nearly parallel: (b f - c e) / (a e - b^2) is noise below sin^2(angle) ~ eps; the cross-product form
    # keeps s accurate, so the distance stays exact (the dense grid checks it to its resolution)
    for angle in (1e-15, 1e-12, 1e-9, 1e-6):
        _check(z, x, [1.2, 0.1, 0.0], [1.2 + np.cos(angle), 0.1 + np.sin(angle), 0.0])
        _check(z, x, [-0.5, 0.05, 0.0], [0.5, 0.05 + 1e-3 * angle, 0.0])


def test_degenerate_segments_are_points():
    p = np.array([0.2, 0.3, -0.1])
    assert segment_distance(p, p, p + 1.0, p + 1.0) == pytest.approx(np.sqrt(3.0), abs=1e-15)
    z = np.zeros(3)
    x = np.array([1.0, 0.0, 0.0])
    assert _check(p, p, z, x) == pytest.approx(np.hypot(0.3, 0.1), abs=1e-15)  # point to segment
    assert _check(z, x, p, p) == pytest.approx(np.hypot(0.3, 0.1), abs=1e-15)
    assert _check(z, x, [2.0, 0.0, 0.0], [2.0, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-15)  # past the end


def test_tiny_crossing_segments_are_not_treated_as_parallel():
    """Regression: the jacket's copy used an absolute parallel threshold (a e - b^2 > 1e-12 m^4), which
    two 1 mm segments crossing at 30 deg miss; its fallback then reported 0.22 mm instead of 0."""
    L = 1e-3
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    got = segment_distance([-L / 2, 0, 0], [L / 2, 0, 0], [-L / 2 * c, -L / 2 * s, 0], [L / 2 * c, L / 2 * s, 0])
    assert got <= 16 * np.finfo(float).eps * L  # rounding of coordinates of size L / 2


def test_points_must_be_2d_or_3d():
    from dressbot.core.errors import InputError

    with pytest.raises(InputError, match="b1: expected a 2-D or 3-D point"):
        segment_distance([0, 0], [1, 0], [0, 1], [1, 1, 1, 1])


def test_vector_norm_is_numpys_norm_bit_for_bit():
    from dressbot.core.geometry import vector_norm

    rng = np.random.default_rng(5)
    for _ in range(200):
        v = rng.normal(size=int(rng.integers(1, 9))) * 10.0 ** rng.uniform(-8, 8)
        assert vector_norm(v) == float(np.linalg.norm(v))
        M = rng.normal(size=(3, 4))
        assert vector_norm(M.T) == float(np.linalg.norm(M.T))  # not C-contiguous: numpy's order kept
        assert vector_norm(M[:, 1]) == float(np.linalg.norm(M[:, 1]))
    assert vector_norm([3, 4]) == 5.0
    assert math.isnan(vector_norm([1.0, float("nan")]))
    # the 3-vectors' Python path: the same sum order, over 60 decades, with subnormals and infinities
    V = rng.normal(size=(20000, 3)) * 10.0 ** rng.uniform(-30, 30, size=(20000, 1))
    V[::11, 2] = 5e-324
    for v in V:
        assert vector_norm(v) == float(np.linalg.norm(v))
    assert vector_norm(np.array([np.inf, 0.0, 1.0])) == math.inf
    assert math.isnan(vector_norm(np.array([np.nan, 0.0, 1.0])))


def test_cross3_is_numpys_cross_bit_for_bit():
    from dressbot.core.geometry import cross3

    rng = np.random.default_rng(6)
    for _ in range(500):
        a, b = rng.normal(size=3) * 10.0 ** rng.uniform(-6, 6), rng.normal(size=3)
        assert cross3(a, b).tobytes() == np.cross(a, b).tobytes()
    assert cross3([1, 0, 0], [0.0, 1.0, 0.0]).tolist() == [0.0, 0.0, 1.0]

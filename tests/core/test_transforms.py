"""core.transforms against scipy.spatial.transform.Rotation, the independent reference.

Tolerances follow the arithmetic: inputs and results are O(1) and each function is a few dozen
roundings, so the bounds are small multiples of the machine epsilon ``EPS``. Both sides carry their own
rounding, hence the factors below are sums of both error budgets, not one machine's observed error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dressbot.core.errors import InputError
from dressbot.core.transforms import (
    angle_between,
    invert_transform,
    make_transform,
    matrices_from_quats,
    matrix_from_quat,
    matrix_from_rpy,
    quat_from_matrix,
    quat_from_orthonormal_matrix,
    quat_multiply,
    rot_x,
    rot_y,
    rot_z,
    rotation_error,
    rpy_from_matrix,
    transform_points,
    unit_quat_product,
)

EPS = float(np.finfo(float).eps)


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    return Rotation.random(n, random_state=int(rng.integers(2**31))).as_matrix()


def _unit(rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


@pytest.mark.parametrize("angle_rad", [0.0, 1e-6, math.pi / 2, math.pi - 1e-6, math.pi])
def test_rotation_error_matches_scipy_rotvec_at_every_angle(angle_rad):
    """Regression (issue 11): near pi the old branch took the axis from one column of (R + I) / 2 without
    a sign, so at pi - 1e-6 it could return the opposite rotation vector (an error of ~2 pi)."""
    rng = np.random.default_rng(int(angle_rad * 1e6))
    for R_current in _random_rotations(rng, 50):
        axis = _unit(rng)
        R_desired = Rotation.from_rotvec(angle_rad * axis).as_matrix() @ R_current
        ref = Rotation.from_matrix(R_desired @ R_current.T).as_rotvec()
        got = rotation_error(R_desired, R_current)
        # R_d R^T: 3-term dot products of entries <= 1, so ~3 eps per entry on either side; angle (atan2)
        # and axis (skew part, or a row of the symmetric part over sqrt of its diagonal) add a few eps
        # each, times the angle <= pi: 64 eps bounds both implementations' errors together.
        err = np.abs(got - ref).max()
        if angle_rad == math.pi:  # exactly pi: e and -e are the same rotation, the sign is arbitrary
            err = min(err, np.abs(got + ref).max())
        assert err <= 64 * EPS, (angle_rad, got, ref)
        assert np.linalg.norm(got) <= math.pi + 4 * EPS


def test_rotation_error_is_zero_for_equal_rotations_and_antisymmetric():
    rng = np.random.default_rng(1)
    A, B = _random_rotations(rng, 2)
    np.testing.assert_allclose(rotation_error(A, A), 0.0, atol=8 * EPS)  # A A^T = I up to ~3 eps
    small = Rotation.from_rotvec([0.01, -0.02, 0.03]).as_matrix() @ B
    np.testing.assert_allclose(rotation_error(small, B), -rotation_error(B, small), atol=16 * EPS)


def test_quaternions_are_wxyz_with_w_nonnegative():
    theta = 0.7
    np.testing.assert_allclose(quat_from_matrix(rot_z(theta)), [math.cos(theta / 2), 0, 0, math.sin(theta / 2)],
                               atol=4 * EPS)
    rng = np.random.default_rng(2)
    Rs = _random_rotations(rng, 200)
    # include rotations by ~pi (trace near -1: the other branches of the matrix -> quaternion conversion)
    Rs = np.concatenate([Rs, [Rotation.from_rotvec((math.pi - d) * _unit(rng)).as_matrix()
                              for d in (0.0, 1e-9, 1e-3) for _ in range(20)]])
    for R in Rs:
        q = quat_from_matrix(R)
        ref = Rotation.from_matrix(R).as_quat(scalar_first=True)
        ref = -ref if ref[0] < 0 else ref
        if abs(q[0]) <= 4 * EPS:  # w ~ 0: q and -q both have w >= 0 up to rounding
            ref = ref if np.dot(ref, q) >= 0 else -ref
        assert q[0] >= 0.0
        # Shepperd's branches: sums of <= 4 entries, a sqrt and a division by a number >= 1/2
        np.testing.assert_allclose(q, ref, atol=16 * EPS)
        np.testing.assert_allclose(matrix_from_quat(q), R, atol=16 * EPS)


def test_matrix_from_quat_matches_scipy_and_normalises():
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = rng.normal(size=4)
        ref = Rotation.from_quat(q, scalar_first=True).as_matrix()
        # normalisation (~2 eps) then entries that are sums of 2-3 products of components <= 1
        np.testing.assert_allclose(matrix_from_quat(q), ref, atol=16 * EPS)
        np.testing.assert_allclose(matrix_from_quat(3.0 * q), matrix_from_quat(q), atol=8 * EPS)


def test_quat_multiply_composes_like_matrices_and_broadcasts():
    q1 = Rotation.random(30, random_state=5).as_quat(scalar_first=True)
    q2 = Rotation.random(random_state=6).as_quat(scalar_first=True)
    batch = quat_multiply(q1, q2)
    assert batch.shape == (30, 4)
    for i in range(30):
        single = quat_multiply(q1[i], q2)
        np.testing.assert_allclose(batch[i], single, atol=4 * EPS)
        ref = (Rotation.from_quat(q1[i], scalar_first=True) * Rotation.from_quat(q2, scalar_first=True))
        np.testing.assert_allclose(matrix_from_quat(single), ref.as_matrix(), atol=32 * EPS)
        np.testing.assert_allclose(matrix_from_quat(single), matrix_from_quat(q1[i]) @ matrix_from_quat(q2),
                                   atol=32 * EPS)
    u = unit_quat_product(q1, q2)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=4 * EPS)
    assert np.all(u[:, 0] >= 0.0)
    flip = np.where(batch[:, :1] < 0, -1.0, 1.0)
    np.testing.assert_allclose(u, flip * batch / np.linalg.norm(batch, axis=1, keepdims=True), atol=4 * EPS)


def test_rpy_is_urdf_fixed_axis_xyz():
    rng = np.random.default_rng(7)
    for _ in range(100):
        rpy = rng.uniform([-math.pi, -math.pi / 2, -math.pi], [math.pi, math.pi / 2, math.pi])
        R = matrix_from_rpy(rpy)
        np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=16 * EPS)  # extrinsic
        np.testing.assert_allclose(R, rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0]), atol=16 * EPS)
        # away from gimbal lock the angles come back; at it only the matrix does (below)
        if abs(abs(rpy[1]) - math.pi / 2) > 1e-3:
            np.testing.assert_allclose(matrix_from_rpy(rpy_from_matrix(R)), R, atol=32 * EPS)
    for pitch in (math.pi / 2, -math.pi / 2):
        R = matrix_from_rpy([0.4, pitch, -1.1])
        roll, back_pitch, _ = rpy_from_matrix(R)
        assert back_pitch == pytest.approx(pitch, abs=1e-7)  # asin-like: sqrt(eps) at +-pi/2
        assert roll == 0.0
        np.testing.assert_allclose(matrix_from_rpy(rpy_from_matrix(R)), R, atol=1e-7)


@pytest.mark.parametrize("angle_rad", [0.0, 1e-9, 1e-4, math.pi / 2, math.pi - 1e-9, math.pi])
def test_angle_between_is_accurate_near_0_and_pi(angle_rad):
    """arccos of the dot product is off by up to 1.5e-8 rad near 0 and pi; the Kahan form is not."""
    rng = np.random.default_rng(8)
    for R in _random_rotations(rng, 20):
        u = R @ np.array([1.0, 0.0, 0.0])
        v = R @ np.array([math.cos(angle_rad), math.sin(angle_rad), 0.0])
        # rotating the two unit vectors rounds each component by ~2 eps: the true angle between the
        # rounded vectors is within ~4 eps of angle_rad, and the formula adds a few eps
        assert angle_between(3.0 * u, v) == pytest.approx(angle_rad, abs=16 * EPS)
    with pytest.raises(InputError, match="zero-length"):
        angle_between([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])


def test_matrices_from_quats_equals_matrix_from_quat_row_for_row_bit_for_bit():
    rng = np.random.default_rng(4)
    q = rng.normal(size=(500, 4)) * rng.uniform(1e-3, 1e3, size=(500, 1))  # unnormalised, many scales
    batch = matrices_from_quats(q)
    rows = np.stack([matrix_from_quat(r) for r in q])
    assert batch.shape == (500, 3, 3)
    assert batch.tobytes() == rows.tobytes()
    with pytest.raises(InputError, match="zero quaternion"):
        matrices_from_quats([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    with pytest.raises(InputError, match=r"\(n, 4\)"):
        matrices_from_quats([1.0, 0.0, 0.0, 0.0])


def test_quat_from_orthonormal_matrix_equals_quat_from_matrix_bit_for_bit():
    """Random rotations (every branch of the conversion: trace > 0 and each largest diagonal entry) and the
    capsule proxies' frames (columns from normalised cross products)."""
    from dressbot.sim.proxies import _quat_z_to

    rng = np.random.default_rng(8)
    mats = list(Rotation.random(400, random_state=9).as_matrix())
    mats += [rot_x(math.pi), rot_y(math.pi), rot_z(math.pi), np.eye(3), rot_x(math.pi) @ rot_z(0.5 * math.pi)]
    branches = set()
    for M in mats:
        M = np.ascontiguousarray(M, dtype=np.float64)
        got, want = quat_from_orthonormal_matrix(M), quat_from_matrix(M)
        assert got.tobytes() == want.tobytes()
        d = np.diag(M)
        branches.add(-1 if np.trace(M) > 0 else int(np.argmax(d)))
    assert branches == {-1, 0, 1, 2}
    from dressbot.core.geometry import cross3, vector_norm

    for d in rng.normal(size=(300, 3)) * rng.uniform(1e-3, 1.0, size=(300, 1)):
        z = d / max(vector_norm(d), 1e-12)
        x = cross3((1.0, 0.0, 0.0) if abs(z[0]) < 0.9 else (0.0, 1.0, 0.0), z)
        x /= vector_norm(x)
        assert _quat_z_to(d).tobytes() == quat_from_matrix(np.column_stack([x, cross3(z, x), z])).tobytes()


def test_bad_rotations_and_quaternions_name_the_argument():
    with pytest.raises(InputError, match="R: expected a .3, 3. rotation"):
        quat_from_matrix(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match="R: expected a .3, 3. rotation"):
        quat_from_matrix(2.0 * np.eye(3))
    with pytest.raises(InputError, match="zero quaternion"):
        matrix_from_quat([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="q_wxyz"):
        matrix_from_quat([1.0, 0.0, np.nan, 0.0])
    with pytest.raises(InputError, match="rpy_rad"):
        matrix_from_rpy([0.1, 0.2])


def test_transforms_round_trip():
    rng = np.random.default_rng(9)
    R = _random_rotations(rng, 1)[0]
    p = np.array([0.3, -1.2, 2.0])
    T = make_transform(R, p)
    P = rng.uniform(-2, 2, (50, 3))
    back = transform_points(invert_transform(T), transform_points(T, P))
    # coordinates up to ~4 m through two rigid transforms: ~6 roundings of magnitude 4 each way
    np.testing.assert_allclose(back, P, atol=64 * EPS * 4)
    np.testing.assert_allclose(invert_transform(T) @ T, np.eye(4), atol=32 * EPS * 2)
    np.testing.assert_allclose(transform_points(T, P[0]), R @ P[0] + p, atol=16 * EPS * 4)
    with pytest.raises(InputError, match="p: expected a .3,. translation"):
        make_transform(R, [0.0, 1.0])

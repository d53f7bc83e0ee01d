"""Frames and rotations, through :mod:`pytransform3d`.

Conventions used everywhere in dressbot:

* quaternions are ``(w, x, y, z)`` — MuJoCo's order, which is also pytransform3d's (scipy's default is
  ``(x, y, z, w)``); unit norm; :func:`quat_from_matrix` returns the ``w >= 0`` one of ``q`` and ``-q``;
* ``R_a_b`` is the rotation of frame ``b`` expressed in frame ``a``; ``p_a_b`` the origin of ``b`` in ``a``;
  ``T_a_b`` the 4x4 homogeneous transform with both, so that ``p_a = T_a_b @ p_b``;
* ``rpy`` is the URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z,
  i.e. ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (pytransform3d: extrinsic Euler angles x, y, z);
* rotation-vector (axis-angle) errors are in [rad].

The functions are thin wrappers that fix these conventions and turn pytransform3d's ``ValueError`` into
:class:`~dressbot.core.errors.InputError` naming the argument. Two stay in plain numpy, each saying why:
:func:`rotation_error` (called every control step) and :func:`transform_points` (point clouds).
"""

from __future__ import annotations

import math

import numpy as np
import pytransform3d.batch_rotations as pb
import pytransform3d.rotations as pr
import pytransform3d.transformations as pt
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


#: largest deviation of ``R R^T`` from the identity accepted for a rotation matrix (pytransform3d's tolerance)
ROTATION_TOLERANCE = 1e-6


def _rotation(R: ArrayLike, name: str) -> F64:
    """``R`` as a float (3, 3) rotation matrix: ``R R^T = I`` within :data:`ROTATION_TOLERANCE`, det > 0.

    The same test as pytransform3d's ``check_matrix``, written out once here: that one costs ~0.4 ms a
    call (``allclose``), more than a whole control step of the kinematic robot.
    """
    M = np.asarray(R, dtype=np.float64)
    if M.shape != (3, 3) or not np.all(np.isfinite(M)):
        raise InputError(f"{name}: expected a finite (3, 3) rotation matrix, got shape {M.shape}")
    dev = float(np.max(np.abs(M @ M.T - np.eye(3))))
    if dev > ROTATION_TOLERANCE:
        raise InputError(f"{name}: expected a (3, 3) rotation matrix (R R^T differs from I by {dev:.2g})")
    if float(np.linalg.det(M)) < 0.0:
        raise InputError(f"{name}: expected a (3, 3) rotation matrix, got a reflection (det < 0)")
    return M


def _canonical(q: F64) -> F64:
    """Unit quaternions (..., 4) in the ``w >= 0`` hemisphere."""
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)


def rot_x(angle_rad: float) -> F64:
    """Rotation matrix about x by ``angle_rad`` [rad]."""
    return np.asarray(pr.active_matrix_from_angle(0, angle_rad), dtype=np.float64)


def rot_y(angle_rad: float) -> F64:
    """Rotation matrix about y by ``angle_rad`` [rad]."""
    return np.asarray(pr.active_matrix_from_angle(1, angle_rad), dtype=np.float64)


def rot_z(angle_rad: float) -> F64:
    """Rotation matrix about z by ``angle_rad`` [rad]."""
    return np.asarray(pr.active_matrix_from_angle(2, angle_rad), dtype=np.float64)


def matrix_from_rpy(rpy_rad: ArrayLike) -> F64:
    """URDF roll-pitch-yaw (fixed axes x, y, z) [rad] -> rotation matrix ``Rz @ Ry @ Rx``."""
    e = np.asarray(rpy_rad, dtype=float)
    if e.shape != (3,):
        raise InputError(f"rpy_rad: expected 3 angles (roll, pitch, yaw), got shape {e.shape}")
    return np.asarray(pr.matrix_from_euler(e, 0, 1, 2, extrinsic=True), dtype=np.float64)


def rpy_from_matrix(R: ArrayLike) -> tuple[float, float, float]:
    """Rotation matrix (3, 3) -> URDF roll-pitch-yaw [rad] with ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    Pitch is in [-pi/2, pi/2]. At gimbal lock (pitch = +-pi/2) only roll -+ yaw is defined and
    pytransform3d puts it all in yaw (roll = 0); the matrix is reproduced either way.

    Raises:
        InputError: ``R`` is not a rotation matrix.
    """
    e = pr.euler_from_matrix(_rotation(R, "R"), 0, 1, 2, extrinsic=True)
    return (float(e[0]), float(e[1]), float(e[2]))


#: rotation of an optical frame (z forward, x right, y down) in a ROS ``camera_link`` (x forward, z up)
R_LINK_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def optical_from_camera_link_rpy(rpy_rad: ArrayLike) -> F64:
    """Optical-frame rotation of a camera whose ``camera_link`` (x forward, y left, z up) has URDF ``rpy``.

    This is the convention dressbot uses for the Euler angles of seed 002's Kinect poses
    ((139, 80, 37) deg and (0, 0, 121) deg): fixed-axis roll-pitch-yaw of the camera link, as a ROS
    static transform gives them. With it, Kinect 1 looks down at the shoe platform (pitch 80 deg), as
    the paper says. See docs/conventions.md.
    """
    return matrix_from_rpy(rpy_rad) @ R_LINK_OPTICAL


def quat_from_matrix(R: ArrayLike) -> F64:
    """Rotation matrix (3, 3) -> unit quaternion ``(w, x, y, z)`` with ``w >= 0``.

    Raises:
        InputError: ``R`` is not a rotation matrix (within pytransform3d's 1e-6).
    """
    q = np.asarray(pr.quaternion_from_matrix(_rotation(R, "R"), strict_check=False), dtype=np.float64)
    return _canonical(q)


def quat_from_orthonormal_matrix(M: F64) -> F64:
    """:func:`quat_from_matrix` of a float (3, 3) matrix that is a rotation by construction, unchecked.

    The same number bit for bit: pytransform3d's ``quaternion_from_matrix`` branches and float operations
    in the same order (IEEE doubles in Python floats, the trace from ``np.trace``), then :func:`_canonical`.
    13 us a call against :func:`quat_from_matrix`'s 101 us (its check and pytransform3d's); the capsule
    proxies of a camera image (``sim.proxies``, one frame per capsule and image) use it.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = M.tolist()
    trace = float(np.trace(M))  # as pytransform3d forms it (numpy's summation order)
    if trace > 0.0:
        s = math.sqrt(1.0 + trace)
        q = (0.5 * s, 0.5 / s * (r21 - r12), 0.5 / s * (r02 - r20), 0.5 / s * (r10 - r01))
    elif r00 > r11 and r00 > r22:
        s = math.sqrt(1.0 + r00 - r11 - r22)
        q = (0.5 / s * (r21 - r12), 0.5 * s, 0.5 / s * (r10 + r01), 0.5 / s * (r02 + r20))
    elif r11 > r22:
        s = math.sqrt(1.0 + r11 - r00 - r22)
        q = (0.5 / s * (r02 - r20), 0.5 / s * (r10 + r01), 0.5 * s, 0.5 / s * (r21 + r12))
    else:
        s = math.sqrt(1.0 + r22 - r00 - r11)
        q = (0.5 / s * (r10 - r01), 0.5 / s * (r02 + r20), 0.5 / s * (r21 + r12), 0.5 * s)
    return _canonical(np.array(q, dtype=np.float64))


def _quat(q_wxyz: ArrayLike, name: str) -> F64:
    q = np.asarray(q_wxyz, dtype=float)
    if q.shape[-1:] != (4,) or not np.all(np.isfinite(q)):
        raise InputError(f"{name}: expected finite (w, x, y, z) quaternions (..., 4), got shape {q.shape}")
    if np.any(np.linalg.norm(q, axis=-1) == 0.0):
        raise InputError(f"{name}: a zero quaternion is not a rotation")
    return q


def matrix_from_quat(q_wxyz: ArrayLike) -> F64:
    """Quaternion ``(w, x, y, z)`` (normalised first) -> rotation matrix (3, 3)."""
    q = _quat(q_wxyz, "q_wxyz")
    if q.shape != (4,):
        raise InputError(f"q_wxyz: expected one quaternion (4,), got shape {q.shape}")
    return np.asarray(pr.matrix_from_quaternion(q), dtype=np.float64)


def matrices_from_quats(q_wxyz: ArrayLike) -> F64:
    """Quaternions (n, 4) ``(w, x, y, z)`` (each normalised first) -> rotation matrices (n, 3, 3).

    Row for row the same numbers as :func:`matrix_from_quat` (pytransform3d's formula, the same operations
    in the same order, and each norm from the row's own dot product as ``np.linalg.norm`` forms it), bit
    for bit, without a Python call chain per row: the T-shirt's plans turn ~2000 orientations into
    matrices per arm and trial.
    """
    q = _quat(q_wxyz, "q_wxyz")
    if q.ndim != 2:
        raise InputError(f"q_wxyz: expected quaternions (n, 4), got shape {q.shape}")
    norm = np.sqrt(np.array([row.dot(row) for row in q], dtype=np.float64))
    u = q / norm[:, None]
    w, x, y, z = u[:, 0], u[:, 1], u[:, 2], u[:, 3]
    x2, y2, z2 = 2.0 * x * x, 2.0 * y * y, 2.0 * z * z
    xy, xz, yz = 2.0 * x * y, 2.0 * x * z, 2.0 * y * z
    xw, yw, zw = 2.0 * x * w, 2.0 * y * w, 2.0 * z * w
    R = np.empty((len(q), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = 1.0 - y2 - z2, xy - zw, xz + yw
    R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = xy + zw, 1.0 - x2 - z2, yz - xw
    R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = xz - yw, yz + xw, 1.0 - x2 - y2
    return R


def quat_multiply(q1: ArrayLike, q2: ArrayLike) -> F64:
    """Hamilton product ``q1 * q2`` of ``(w, x, y, z)`` quaternions, (4,) or broadcast batches (..., 4).

    ``q1 * q2`` rotates by ``q2`` first, then by ``q1`` (as ``R1 @ R2``). No renormalisation.
    """
    a, b = _quat(q1, "q1"), _quat(q2, "q2")
    if a.shape == b.shape == (4,):
        return np.asarray(pr.concatenate_quaternions(a, b), dtype=np.float64)
    a, b = np.broadcast_arrays(a, b)
    return np.asarray(pb.batch_concatenate_quaternions(a, b), dtype=np.float64)


def unit_quat_product(q1: ArrayLike, q2: ArrayLike) -> F64:
    """:func:`quat_multiply`, renormalised and in the ``w >= 0`` hemisphere (the form of :func:`quat_from_matrix`).

    Args:
        q1: (n, 4) or (4,) quaternions ``(w, x, y, z)``.
        q2: (n, 4) or (4,) quaternions, broadcast against ``q1``.

    Returns:
        (n, 4) (or (4,)) unit quaternions.
    """
    return _canonical(quat_multiply(q1, q2))


def rotation_error(R_desired: F64, R_current: F64) -> F64:
    """Orientation error as a rotation vector [rad] in the world frame: ``log(R_d @ R^T)``, angle in [0, pi].

    For small errors, driving an angular velocity ``omega = K * rotation_error`` makes the error decay
    as ``exp(-K t)``.

    Plain numpy on purpose: controllers call it every step, and pytransform3d's
    ``compact_axis_angle_from_matrix`` (even with ``check=False``) takes ~5x as long
    (``benchmarks/bench_foundation.py`` prints the ratio). The same arithmetic choices: the angle from
    ``atan2(sin, cos)``, which is accurate at 0 and pi where ``arccos`` loses half the digits; the axis
    from the skew part below pi/2, and from the symmetric part above, where the skew part vanishes
    (``R_sym = cos(a) I + (1 - cos a) e e^T``, read off its largest diagonal row; the skew part gives the
    sign). Accurate to a few eps at every angle (``tests/core/test_transforms.py``).
    """
    E = (R_desired @ R_current.T).tolist()
    (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = E
    vx, vy, vz = e21 - e12, e02 - e20, e10 - e01  # 2 sin(a) * axis
    norm_v = math.sqrt(vx * vx + vy * vy + vz * vz)
    cos_a = 0.5 * (e00 + e11 + e22 - 1.0)
    angle = math.atan2(0.5 * norm_v, cos_a)
    if cos_a >= 0.0:  # angle <= pi / 2
        if norm_v == 0.0:
            return np.zeros(3)
        f = angle / norm_v
        return np.array([f * vx, f * vy, f * vz])
    # angle > pi / 2: e e^T = (R_sym - cos(a) I) / (1 - cos(a)); the row of its largest diagonal entry,
    # divided by the square root of that entry, is +-e
    d = (e00, e11, e22)
    k = d.index(max(d))
    row = [0.5 * (E[k][j] + E[j][k]) for j in range(3)]
    row[k] = d[k] - cos_a
    ax, ay, az = row
    inv = 1.0 / math.sqrt(ax * ax + ay * ay + az * az)
    if ax * vx + ay * vy + az * vz < 0.0:
        inv = -inv
    f = angle * inv
    return np.array([f * ax, f * ay, f * az])


def make_transform(R: ArrayLike, p: ArrayLike) -> F64:
    """Homogeneous transform (4, 4) from rotation (3, 3) and translation (3,) [m] (``R`` is not re-validated)."""
    pv = np.asarray(p, dtype=float)
    if pv.shape != (3,):
        raise InputError(f"p: expected a (3,) translation, got shape {pv.shape}")
    return np.asarray(pt.transform_from(np.asarray(R, dtype=float), pv), dtype=np.float64)


def invert_transform(T: F64) -> F64:
    """Inverse of a rigid homogeneous transform (4, 4) (not re-validated: callers pass built transforms)."""
    return np.asarray(pt.invert_transform(T, check=False), dtype=np.float64)


def transform_points(T: F64, points: ArrayLike) -> F64:
    """Apply ``T`` (4, 4) to points (n, 3) or (3,) [m].

    Plain numpy: pytransform3d's ``transform`` takes homogeneous (n, 4) points, which would copy every
    point cloud once more.
    """
    P = np.asarray(points, dtype=float)
    return P @ T[:3, :3].T + T[:3, 3]


def angle_between(u: ArrayLike, v: ArrayLike) -> float:
    """Angle [rad] between two non-zero vectors, in [0, pi].

    pytransform3d's ``angle_between_vectors`` (Kahan's ``2 atan2(|a - b|, |a + b|)`` of the unit vectors),
    accurate to a few eps also near 0 and pi, where ``arccos`` of the dot product is off by up to
    sqrt(2 eps) = 1.5e-8 rad.
    """
    a = np.asarray(u, dtype=float)
    b = np.asarray(v, dtype=float)
    if float(np.linalg.norm(a)) == 0.0 or float(np.linalg.norm(b)) == 0.0:
        raise InputError("angle_between: a zero-length vector has no direction")
    return float(pr.angle_between_vectors(a, b))

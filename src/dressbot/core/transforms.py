"""Frames and rotations.

Conventions used everywhere in dressbot:

* quaternions are ``(w, x, y, z)`` (MuJoCo's order), unit norm;
* ``R_a_b`` is the rotation of frame ``b`` expressed in frame ``a``; ``p_a_b`` the origin of ``b`` in ``a``;
  ``T_a_b`` the 4x4 homogeneous transform with both, so that ``p_a = T_a_b @ p_b``;
* ``rpy`` is the URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z,
  i.e. ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``;
* rotation-vector (axis-angle) errors are in [rad].

Small, allocation-light functions, because controllers call them every step.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


def rot_x(angle_rad: float) -> F64:
    """Rotation matrix about x by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> F64:
    """Rotation matrix about y by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> F64:
    """Rotation matrix about z by ``angle_rad`` [rad]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def matrix_from_rpy(rpy_rad: ArrayLike) -> F64:
    """URDF roll-pitch-yaw (fixed axes x, y, z) [rad] -> rotation matrix ``Rz @ Ry @ Rx``."""
    r, p, y = np.asarray(rpy_rad, dtype=float)
    return rot_z(y) @ rot_y(p) @ rot_x(r)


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
    """Rotation matrix (3, 3) -> unit quaternion ``(w, x, y, z)`` with ``w >= 0``."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = np.array([(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s])
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = np.array([(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = np.array([(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def matrix_from_quat(q_wxyz: ArrayLike) -> F64:
    """Unit quaternion ``(w, x, y, z)`` -> rotation matrix (3, 3)."""
    w, x, y, z = np.asarray(q_wxyz, dtype=float) / np.linalg.norm(q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_multiply(q1: ArrayLike, q2: ArrayLike) -> F64:
    """Hamilton product ``q1 * q2`` of ``(w, x, y, z)`` quaternions."""
    w1, x1, y1, z1 = np.asarray(q1, dtype=float)
    w2, x2, y2, z2 = np.asarray(q2, dtype=float)
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def rotation_error(R_desired: F64, R_current: F64) -> F64:
    """Orientation error as a rotation vector [rad] in the world frame: ``log(R_d @ R^T)``.

    For small errors, driving an angular velocity ``omega = K * rotation_error`` makes the error decay
    as ``exp(-K t)``.
    """
    R_err = R_desired @ R_current.T
    cos_angle = max(-1.0, min(1.0, 0.5 * (R_err[0, 0] + R_err[1, 1] + R_err[2, 2] - 1.0)))
    angle = math.acos(cos_angle)
    v = np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0], R_err[1, 0] - R_err[0, 1]])
    if angle < 1e-9:
        return 0.5 * v
    if math.pi - angle < 1e-6:
        # near pi: axis from the symmetric part
        M = 0.5 * (R_err + np.eye(3))
        axis = M[:, int(np.argmax(np.diag(M)))]
        axis = axis / np.linalg.norm(axis)
        return angle * axis
    return angle / (2.0 * math.sin(angle)) * v


def make_transform(R: ArrayLike, p: ArrayLike) -> F64:
    """Homogeneous transform (4, 4) from rotation (3, 3) and translation (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def invert_transform(T: F64) -> F64:
    """Inverse of a rigid homogeneous transform (4, 4)."""
    Ti = np.eye(4)
    Ti[:3, :3] = T[:3, :3].T
    Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return Ti


def transform_points(T: F64, points: ArrayLike) -> F64:
    """Apply ``T`` (4, 4) to points (n, 3) or (3,) [m]."""
    P = np.asarray(points, dtype=float)
    return P @ T[:3, :3].T + T[:3, 3]


def angle_between(u: ArrayLike, v: ArrayLike) -> float:
    """Angle [rad] between two non-zero vectors, in [0, pi]."""
    a = np.asarray(u, dtype=float)
    b = np.asarray(v, dtype=float)
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.acos(max(-1.0, min(1.0, c)))

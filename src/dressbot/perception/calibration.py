"""Camera-to-robot calibration by absolute orientation (Horn 1987, closed-form unit quaternions).

Seed 001, §3.2: "For Kinect-Baxter calibration, we collect a dataset of points observed by Baxter and
Kinect. Then we use absolute orientation calibration [18] to align the frames of reference."

Given corresponding points ``p_camera_i`` and ``p_robot_i``, find ``R, t`` (and optionally a scale)
minimising ``sum |p_robot_i - (s R p_camera_i + t)|^2``. Horn's method: with centred points, the
rotation is the unit quaternion that is the eigenvector of the largest eigenvalue of the symmetric 4x4
matrix ``N`` built from the cross-covariance ``M = sum p'_camera p'_robot^T``.

B. K. P. Horn, "Closed-form solution of absolute orientation using unit quaternions", J. Opt. Soc. Am.
A 4(4), 629-642, 1987. DOI: 10.1364/JOSAA.4.000629.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.core.transforms import make_transform, matrix_from_quat

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Calibration:
    """Result of an absolute-orientation fit ``p_robot = scale * R_robot_camera @ p_camera + p_robot_camera``.

    Attributes:
        T_robot_camera: (4, 4) rigid transform from camera to robot frame (scale excluded).
        scale: similarity scale (1 unless estimated) [1].
        residuals_m: (n,) distance of each mapped camera point from its robot point [m].
        rms_m: RMS of ``residuals_m`` [m].
    """

    T_robot_camera: F64
    scale: float
    residuals_m: F64
    rms_m: float

    def apply(self, p_camera: ArrayLike) -> F64:
        """Map camera-frame points (n, 3) or (3,) [m] into the robot frame."""
        P = np.asarray(p_camera, dtype=float)
        return self.scale * P @ self.T_robot_camera[:3, :3].T + self.T_robot_camera[:3, 3]


def absolute_orientation(
    p_camera: ArrayLike,
    p_robot: ArrayLike,
    estimate_scale: bool = False,
    min_spread_m: float = 1e-3,
) -> Calibration:
    """Horn's closed-form absolute orientation from corresponding points.

    Args:
        p_camera: (n, 3) points in the camera frame [m], n >= 3, not collinear.
        p_robot: (n, 3) the same points in the robot frame [m].
        estimate_scale: also fit a similarity scale (Horn's symmetric scale formula).
        min_spread_m: the second singular value of the centred camera points must exceed this [m]
            (otherwise the points are (nearly) collinear and the rotation about their line is undefined).

    Returns:
        Calibration with the transform and the residuals.

    Raises:
        InputError: fewer than 3 points, mismatched shapes, NaN, collinear or coincident points.
    """
    A = check_array(p_camera, "p_camera", shape=(None, 3))
    B = check_array(p_robot, "p_robot", shape=(None, 3))
    if A.shape[0] != B.shape[0]:
        raise InputError(f"p_robot: expected {A.shape[0]} points to match p_camera, got {B.shape[0]}")
    if A.shape[0] < 3:
        raise InputError(
            f"p_camera: absolute orientation needs at least 3 corresponding points, got {A.shape[0]}",
            hint="collect more calibration points at well-separated positions",
        )
    ca, cb = A.mean(axis=0), B.mean(axis=0)
    Ac, Bc = A - ca, B - cb
    for name, X in (("p_camera", Ac), ("p_robot", Bc)):
        sv = np.linalg.svd(X, compute_uv=False)
        if sv[1] <= min_spread_m:
            raise InputError(
                f"{name}: the points are collinear or coincident (second singular value {sv[1]:.2e} m "
                f"<= {min_spread_m:.0e} m); the rotation is not determined",
                hint="collect calibration points that span a plane or a volume, not a line",
            )
    M = Ac.T @ Bc  # M[a, b] = sum_i A_i[a] B_i[b]
    Sxx, Sxy, Sxz = M[0]
    Syx, Syy, Syz = M[1]
    Szx, Szy, Szz = M[2]
    N = np.array(
        [
            [Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx],
            [Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz],
            [Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy],
            [Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz],
        ]
    )
    _, vecs = np.linalg.eigh(N)
    q = vecs[:, -1]  # (w, x, y, z) of the largest eigenvalue
    R = matrix_from_quat(q)
    if estimate_scale:
        s = float(np.sqrt(np.sum(Bc**2) / np.sum(Ac**2)))  # Horn's symmetric scale
    else:
        s = 1.0
    t = cb - s * R @ ca
    mapped = s * A @ R.T + t
    res = np.linalg.norm(mapped - B, axis=1)
    return Calibration(make_transform(R, t), s, res, float(np.sqrt(np.mean(res**2))))

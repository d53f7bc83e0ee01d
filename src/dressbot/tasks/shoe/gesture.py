"""How people point (issue 16): the fingertip on the eye-target line, read by the robot along the forearm.

People aim a pointing finger by placing the fingertip on the line from their (dominant) eye to the
target, the eye-fingertip line (Henriques & Crawford, J. Neurophysiol. 87:1677, 2002), while the seed 002
robot extends the elbow->wrist line (eqs. (1)-(2)). The two lines cross at the fingertip and nowhere
else, so the robot sees a systematic, person-specific error that depends on the target's direction
and distance, in azimuth and in elevation; distant-pointing studies measure such offsets and correct
them with per-user models (Mayer et al., CHI 2018, doi:10.1145/3173574.3174227).

The gesture, for a shoulder ``S``, an eye ``Y`` and a target ``T`` (world frame [m]):

1. the aiming origin ``O = S + w (Y - S)`` (``w`` = :attr:`ArmGeometry.eye_weight`, the person's
   strategy: 1 the eye-fingertip line, 0 whole-arm pointing from the shoulder), the aim direction
   ``u = unit(T - O)``, perturbed by the per-gesture motor scatter (azimuth and
   elevation, SD ``scatter_rad`` each);
2. the fingertip ``F = O + t u`` at the reach ``|F - S| = reach_fraction * L`` with ``L`` = upper arm
   + forearm + hand (the larger root: in front of the origin);
3. the elbow ``E`` on the circle of points at the upper-arm length from ``S`` and the forearm+hand
   length from ``F``, at its lowest point (the elbow hangs; a straight arm puts it on the S-F line);
4. the wrist ``W`` on E->F at the forearm length (wrist straight), the hand point halfway along the
   hand.

The eye sits on the head sphere: ``EYE_FORWARD_FRACTION`` of the head radius in front of its centre,
``EYE_ABOVE_CENTRE_H`` x stature above it (standing eye height 0.936 H vs. head centre 0.927 H in the
anthropometric proportions of ``humans.anthropometry``) and half the interpupillary distance to the side of
the dominant eye.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_vector
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]

#: eye in front of the head sphere's centre, fraction of its radius (our choice: eyes near its front)
EYE_FORWARD_FRACTION = 0.8
#: eye height above the head sphere's centre, fraction of stature ((0.936 - 0.927) H, see above)
EYE_ABOVE_CENTRE_H = 0.009
#: interpupillary distance [m] (adult mean 63 mm, Dodgson, Proc. SPIE 5291, 2004)
INTERPUPILLARY_M = 0.063


def _unit(v: F64) -> F64:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise InputError("gesture: zero-length direction")
    return v / n


@dataclass(frozen=True)
class ArmGeometry:
    """One person's pointing arm and eye.

    Attributes:
        upper_arm_m: shoulder -> elbow [m]; forearm_m: elbow -> wrist [m]; hand_m: wrist -> fingertip [m].
        reach_fraction: shoulder -> fingertip distance as a fraction of the full arm (strategy: ~1 for
            a straight arm, smaller for a bent one).
        eye_weight: where the aiming line starts (strategy): 1 = the eye (the eye-fingertip line), 0 = the
            shoulder (whole-arm pointing, the arm itself aimed at the target); in between, the point that
            fraction of the way from the shoulder to the eye.
    """

    upper_arm_m: float
    forearm_m: float
    hand_m: float
    reach_fraction: float
    eye_weight: float = 1.0

    @property
    def length_m(self) -> float:
        return self.upper_arm_m + self.forearm_m + self.hand_m


@dataclass(frozen=True)
class Gesture:
    """A pointing gesture: eye, shoulder, elbow, wrist, hand and fingertip (world frame [m])."""

    eye: F64
    shoulder: F64
    elbow: F64
    wrist: F64
    hand: F64
    fingertip: F64


def eye_position(head_centre: ArrayLike, forward: ArrayLike, right: ArrayLike, head_radius_m: float,
                 stature_m: float, dominant_eye: str) -> F64:
    """The dominant eye from the head joint (world [m]); ``forward``/``right``: the person's horizontal axes."""
    if dominant_eye not in ("left", "right"):
        raise InputError(f"dominant_eye: expected 'left' or 'right', got {dominant_eye!r}")
    c = check_vector(head_centre, "head_centre", 3)
    f = _unit(check_vector(forward, "forward", 3))
    r = _unit(check_vector(right, "right", 3))
    side = 1.0 if dominant_eye == "right" else -1.0
    return c + EYE_FORWARD_FRACTION * head_radius_m * f + side * INTERPUPILLARY_M / 2 * r + \
        np.array([0.0, 0.0, EYE_ABOVE_CENTRE_H * stature_m])


def perturb(direction: F64, d_azimuth_rad: float, d_elevation_rad: float) -> F64:
    """``direction`` turned by ``d_azimuth_rad`` about the vertical and raised by ``d_elevation_rad``."""
    d = _unit(np.asarray(direction, dtype=float))
    az = math.atan2(d[1], d[0]) + d_azimuth_rad
    el = math.atan2(d[2], math.hypot(d[0], d[1])) + d_elevation_rad
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def point_gesture(eye: ArrayLike, shoulder: ArrayLike, target: ArrayLike, arm: ArmGeometry,
                  d_azimuth_rad: float = 0.0, d_elevation_rad: float = 0.0) -> Gesture:
    """The arm of a person who puts the fingertip on the (scattered) eye->target line (module docstring).

    Raises:
        InputError: the reach is outside what the arm can do, or the eye->target line never comes within
            the reach of the shoulder.
    """
    y = check_vector(eye, "eye", 3)
    s = check_vector(shoulder, "shoulder", 3)
    t_ = check_vector(target, "target", 3)
    a, b = arm.upper_arm_m, arm.forearm_m + arm.hand_m
    reach = arm.reach_fraction * arm.length_m
    if not (abs(a - b) < reach <= a + b + 1e-12):
        raise InputError(f"gesture: reach {reach:.3f} m impossible for segments {a:.3f} + {b:.3f} m")
    if not 0.0 <= arm.eye_weight <= 1.0:
        raise InputError(f"gesture: eye_weight {arm.eye_weight} outside [0, 1]")
    o = s + arm.eye_weight * (y - s)  # origin of the aiming line
    u = perturb(t_ - o, d_azimuth_rad, d_elevation_rad)
    # |o + t u - s|^2 = reach^2  ->  t^2 + 2 t u.(o - s) + |o - s|^2 - reach^2 = 0
    ys = o - s
    half_b = float(u @ ys)
    disc = half_b**2 - float(ys @ ys) + reach**2
    if disc < 0:
        raise InputError("gesture: the eye-target line passes beyond the arm's reach")
    tt = -half_b + math.sqrt(disc)
    if tt <= 0:
        raise InputError("gesture: the target is behind the aiming origin")
    f = o + tt * u
    e_axis = _unit(f - s)
    cos_al = float(np.clip((a**2 + reach**2 - b**2) / (2 * a * reach), -1.0, 1.0))
    down = np.array([0.0, 0.0, -1.0])
    n = down - (down @ e_axis) * e_axis
    n = _unit(n) if np.linalg.norm(n) > 1e-9 else _unit(np.cross(e_axis, [1.0, 0.0, 0.0]))
    el = s + a * (cos_al * e_axis + math.sqrt(max(0.0, 1 - cos_al**2)) * n)
    fa = _unit(f - el)
    w = el + arm.forearm_m * fa
    return Gesture(y, s, el, w, w + 0.5 * arm.hand_m * fa, f)


def ray_plane(p_from: ArrayLike, p_through: ArrayLike, h_m: float) -> F64 | None:
    """Where the line p_from -> p_through meets the plane z = h ahead of p_from (None: never)."""
    p = check_vector(p_from, "p_from", 3)
    q = check_vector(p_through, "p_through", 3)
    dz = q[2] - p[2]
    if abs(dz) < 1e-12:
        return None
    lam = (h_m - p[2]) / dz
    if lam <= 0:
        return None
    return p + lam * (q - p)


__all__ = ["ArmGeometry", "Gesture", "eye_position", "perturb", "point_gesture", "ray_plane"]

"""Pointing-target estimation from the elbow-wrist line (seed 002, §II-C4, eqs. (1)-(3)).

All points are in the robot frame [m], z up; the shoes lie on the plane ``z = h``.

Notation: ``p_e`` elbow, ``p_w`` wrist, ``p_t`` pointing target on the shoe plane, ``p_s`` shoe
positions. Angles ``theta`` are measured in the xy plane from the robot's x axis [rad], as eqs. (5)-(6).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_vector
from dressbot.core.errors import PerceptionError


def planar_angle(x: float, y: float) -> float:
    """Angle of the vector (x, y) from the x axis, eqs. (5)-(6) [rad] in (-pi, pi].

    Eq. (5) is ``atan(y/x)`` corrected by ±pi in the left half-plane; eq. (6) covers ``x = 0``; together
    they equal ``atan2(y, x)`` (with 0 for the zero vector).
    """
    if x == 0.0:  # seed 002, eq. (6)
        return math.pi / 2 if y > 0 else (-math.pi / 2 if y < 0 else 0.0)
    beta = math.atan(y / x)  # seed 002, eq. (5)
    if x < 0 and y > 0:
        beta += math.pi
    elif x < 0 and y < 0:
        beta -= math.pi
    elif x < 0 and y == 0:
        beta = math.pi
    return beta


def pointing_target(p_e: ArrayLike, p_w: ArrayLike, h_m: float) -> NDArray[np.float64]:
    """Intersection of the elbow-wrist line with the plane ``z = h``, eqs. (1)-(2).

    Args:
        p_e: (3,) elbow position [m].
        p_w: (3,) wrist position [m].
        h_m: height of the shoe platform [m].

    Returns:
        p_t: (3,) pointing target [m] with ``p_t[2] == h``.

    Raises:
        PerceptionError: the forearm is horizontal or points up, away from the plane (lambda <= 0).
    """
    e = check_vector(p_e, "p_e", 3)
    w = check_vector(p_w, "p_w", 3)
    dz = w[2] - e[2]
    if abs(dz) < 1e-6:
        raise PerceptionError("pointing: the forearm is horizontal, its line never meets the shoe plane")
    lam = (h_m - e[2]) / dz  # seed 002, eq. (2): s = p_e + lambda (p_w - p_e) with z = h
    if lam <= 0:
        raise PerceptionError("pointing: the forearm points away from the shoe plane")
    return np.array([e[0] + lam * (w[0] - e[0]), e[1] + lam * (w[1] - e[1]), h_m])


def closest_shoe(p_t: ArrayLike, shoes: Mapping[str, ArrayLike]) -> str:
    """Eq. (3): the shoe whose position is nearest the pointing target.

    Args:
        p_t: (3,) pointing target [m].
        shoes: colour -> (3,) shoe (marker) position [m]; only available shoes.

    Raises:
        PerceptionError: no shoe available.
    """
    if not shoes:
        raise PerceptionError("pointing: no shoe is available on the platform")
    t = check_vector(p_t, "p_t", 3)
    return min(shoes, key=lambda s: float(np.linalg.norm(t - np.asarray(shoes[s], dtype=float))))


def user_angle(p_e: ArrayLike, p_w: ArrayLike) -> float:
    """User pointing angle theta^u: direction of p_u = p_w - p_e in the xy plane (§III-A) [rad]."""
    e = check_vector(p_e, "p_e", 3)
    w = check_vector(p_w, "p_w", 3)
    return planar_angle(float(w[0] - e[0]), float(w[1] - e[1]))


def shoe_angle(p_e: ArrayLike, p_s: ArrayLike) -> float:
    """Corrected angle theta^c of a shoe: direction of p_c = p_s - p_e in the xy plane (§III-A) [rad]."""
    e = check_vector(p_e, "p_e", 3)
    s = check_vector(p_s, "p_s", 3)
    return planar_angle(float(s[0] - e[0]), float(s[1] - e[1]))


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi] [rad]."""
    return float(math.atan2(math.sin(a), math.cos(a)))


class PointingEstimate(NamedTuple):
    """One pointing estimate.

    Attributes:
        p_t: (3,) raw target of eq. (2) [m].
        p_t_corrected: (3,) target after the calibration correction, eqs. (8)-(10) [m].
        theta_u_rad: user angle [rad].
        theta_c_rad: corrected angle A theta_u + B [rad].
        shoe: selected shoe colour (eq. (3) on the corrected target).
    """

    p_t: NDArray[np.float64]
    p_t_corrected: NDArray[np.float64]
    theta_u_rad: float
    theta_c_rad: float
    shoe: str


def corrected_target(p_e: ArrayLike, p_t: ArrayLike, theta_c_rad: float, h_m: float) -> NDArray[np.float64]:
    """Eqs. (9)-(10): the target at the raw distance from the elbow, in the corrected direction.

    Eq. (9) writes the distance with the corrected target itself; we read it as the distance of the raw
    target of eq. (2) from the elbow in the xy plane (the only quantity available before correcting),
    and eq. (10) as polar coordinates about the elbow (the paper: "with the user's elbow joint as the
    origin"), i.e. ``x = x_e + d cos(theta^c)``.
    """
    e = check_vector(p_e, "p_e", 3)
    t = check_vector(p_t, "p_t", 3)
    d = math.hypot(t[0] - e[0], t[1] - e[1])  # seed 002, eq. (9)
    return np.array([e[0] + d * math.cos(theta_c_rad), e[1] + d * math.sin(theta_c_rad), h_m])  # eq. (10)


def estimate_pointing(
    p_e: ArrayLike,
    p_w: ArrayLike,
    h_m: float,
    shoes: Mapping[str, ArrayLike],
    a: float = 1.0,
    b_rad: float = 0.0,
) -> PointingEstimate:
    """Full pointing pipeline: eq. (2) target, eq. (8) angle correction, eqs. (9)-(10), eq. (3) selection.

    Args:
        p_e: (3,) elbow [m].
        p_w: (3,) wrist [m].
        h_m: shoe plane height [m].
        shoes: available shoes, colour -> (3,) position [m].
        a: calibration gain A (1 without calibration).
        b_rad: calibration offset B [rad] (0 without calibration).
    """
    p_t = pointing_target(p_e, p_w, h_m)
    th_u = user_angle(p_e, p_w)
    th_c = wrap_angle(a * th_u + b_rad)  # seed 002, eq. (8)
    p_c = corrected_target(p_e, p_t, th_c, h_m)
    return PointingEstimate(p_t, p_c, th_u, th_c, closest_shoe(p_c, shoes))


def elevation_angle(p_from: ArrayLike, p_to: ArrayLike) -> float:
    """Elevation of the direction p_from -> p_to above the horizontal plane [rad] (negative: downwards).

    Not in seed 002: the elevation analogue of the angles of eqs. (5)-(6), for the labelled extension of
    Algorithm 1 that also corrects elevation (``tasks.shoe.personalization``).
    """
    a = check_vector(p_from, "p_from", 3)
    b = check_vector(p_to, "p_to", 3)
    d = b - a
    return float(math.atan2(d[2], math.hypot(d[0], d[1])))


def target_from_angles(p_e: ArrayLike, theta_rad: float, phi_rad: float, h_m: float) -> NDArray[np.float64]:
    """Extension beyond seed 002: where the ray from the elbow with azimuth ``theta_rad`` and elevation
    ``phi_rad`` meets the plane ``z = h`` (eq. (10)'s polar form with the distance from the elevation).

    Raises:
        PerceptionError: the ray does not go down towards the plane.
    """
    e = check_vector(p_e, "p_e", 3)
    drop = e[2] - h_m
    if drop <= 0 or phi_rad >= -1e-6:
        raise PerceptionError("pointing: the corrected ray does not meet the shoe plane")
    d = drop / math.tan(-phi_rad)
    return np.array([e[0] + d * math.cos(theta_rad), e[1] + d * math.sin(theta_rad), h_m])

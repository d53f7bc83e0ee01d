"""Time profiles and Cartesian waypoint trajectories.

* :func:`minimum_jerk` / :func:`minimum_jerk_rate`: the quintic progress ``10 u^3 - 15 u^4 + 6 u^5``
  (Flash & Hogan 1985) that the T-shirt reach, the jacket's joint moves and the shoe's joint moves use;
* :class:`CartesianWaypoints`: linear segments traversed at constant speed (seed 000, §III-D).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_positive
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


@overload
def minimum_jerk(u: float) -> float: ...
@overload
def minimum_jerk(u: NDArray[np.floating] | list[float]) -> F64: ...
def minimum_jerk(u: float | NDArray[np.floating] | list[float]) -> float | F64:
    """Minimum-jerk progress ``s(u) = 10 u^3 - 15 u^4 + 6 u^5`` of normalised time ``u`` (clamped to [0, 1]).

    ``s`` goes from 0 to 1 with zero velocity and acceleration at both ends; its rate peaks at
    ``ds/du = 1.875`` at ``u = 1/2``. A float gives a float, an array an array of the same shape.
    """
    if isinstance(u, float | int):
        v = min(max(float(u), 0.0), 1.0)
        return 10 * v**3 - 15 * v**4 + 6 * v**5
    w = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return np.asarray(10 * w**3 - 15 * w**4 + 6 * w**5, dtype=np.float64)


@overload
def minimum_jerk_rate(u: float) -> float: ...
@overload
def minimum_jerk_rate(u: NDArray[np.floating] | list[float]) -> F64: ...
def minimum_jerk_rate(u: float | NDArray[np.floating] | list[float]) -> float | F64:
    """``ds/du = 30 u^2 - 60 u^3 + 30 u^4`` of :func:`minimum_jerk` (0 outside [0, 1]); divide by the duration
    for a rate per second."""
    if isinstance(u, float | int):
        v = float(u)
        return 30 * v**2 - 60 * v**3 + 30 * v**4 if 0.0 <= v <= 1.0 else 0.0
    w = np.asarray(u, dtype=np.float64)
    return np.where((w >= 0.0) & (w <= 1.0), 30 * w**2 - 60 * w**3 + 30 * w**4, 0.0)


class PathSample(NamedTuple):
    """A sample of a path: position (3,) [m], velocity (3,) [m/s] and whether the path is finished."""

    p: F64
    v: F64
    done: bool


@dataclass
class CartesianWaypoints:
    """Piecewise-linear path through ``points`` (n, 3) [m] at constant ``speed_m_s`` [m/s]."""

    points: F64
    speed_m_s: float
    _cum: F64 = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.points = check_array(self.points, "points", shape=(None, 3))
        if len(self.points) < 2:
            raise InputError("points: a waypoint path needs at least 2 points")
        check_positive(self.speed_m_s, "speed_m_s")
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])

    @property
    def length_m(self) -> float:
        return float(self._cum[-1])

    @property
    def duration_s(self) -> float:
        return self.length_m / self.speed_m_s

    def at(self, t_s: float) -> PathSample:
        """Position and velocity at time ``t_s`` [s] from the start (clamped at the end)."""
        s = min(max(t_s, 0.0) * self.speed_m_s, self.length_m)
        i = int(np.searchsorted(self._cum, s, side="right") - 1)
        i = min(max(i, 0), len(self.points) - 2)
        seg_len = self._cum[i + 1] - self._cum[i]
        d = self.points[i + 1] - self.points[i]
        a = 0.0 if seg_len <= 0 else (s - self._cum[i]) / seg_len
        done = s >= self.length_m - 1e-12
        v = np.zeros(3) if done or seg_len <= 0 else d / seg_len * self.speed_m_s
        return PathSample(self.points[i] + a * d, v, done)


def straight_line(p0: ArrayLike, p1: ArrayLike, speed_m_s: float) -> CartesianWaypoints:
    """A two-point path from ``p0`` to ``p1`` [m]."""
    return CartesianWaypoints(np.array([p0, p1], dtype=float), speed_m_s)

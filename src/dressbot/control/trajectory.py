"""Cartesian waypoint trajectories: linear segments traversed at constant speed (seed 000, §III-D)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_positive
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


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

"""Plain geometric records shared by the body models and the garment mechanics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class BodyCapsule:
    """A body component as a capsule from ``base`` (b_j1) to ``tip`` (b_j2) with ``radius_m`` (rho_j)."""

    name: str
    base: tuple[float, float, float]
    tip: tuple[float, float, float]
    radius_m: float

    @property
    def base_array(self) -> F64:
        return np.asarray(self.base, dtype=float)

    @property
    def tip_array(self) -> F64:
        return np.asarray(self.tip, dtype=float)

    @property
    def length_m(self) -> float:
        """l_j = |b_j2 - b_j1| [m]."""
        return float(np.linalg.norm(self.base_array - self.tip_array))

    @property
    def axis(self) -> F64:
        """Unit axis a_j from the tip to the base."""
        d = self.base_array - self.tip_array
        return d / np.linalg.norm(d)

    def point_at_depth(self, depth_m: float) -> F64:
        """Point on the axis at insertion depth ``s`` [m] from the tip."""
        return self.tip_array + depth_m * self.axis

    def surface_distance_m(self, points_m: F64) -> F64:
        """Distance of points (n, 3) [m] from the capsule's surface (negative inside) [m]."""
        p = np.asarray(points_m, dtype=float).reshape(-1, 3)
        tip, axis = self.tip_array, self.axis
        s = np.clip((p - tip) @ axis, 0.0, self.length_m)
        return np.linalg.norm(p - (tip + s[:, None] * axis), axis=1) - self.radius_m

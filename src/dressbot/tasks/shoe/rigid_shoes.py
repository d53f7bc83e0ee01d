"""The shoes as rigid objects for a robot without a physics world (the kinematic WAM).

The MuJoCo world holds the shoes as free bodies and welds one to the gripper when it closes within
reach of the shoe's grasp site (``SceneBuilder.add_graspable``). The kinematic backend has no bodies, so
:class:`RigidShoes` gives it the same rule as a :class:`~dressbot.sim.interfaces.GarmentCoupling`
registered with ``robot.sim.add_garment``: a gripper that closes with its grasp point within
:data:`GRASP_RADIUS_M` of a free shoe's grasp point holds that shoe (its grasp status reads
``HOLDING``), the shoe then moves with the gripper, and where the gripper opens it drops onto the
platform (its grasp point back at the height it stood at, under the point of release). No force is
returned: in the MuJoCo world the weld carries the shoe's weight through the joint servos, and neither
backend feeds it to the wrench estimate.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.sim.interfaces import GripperState

F64 = NDArray[np.float64]

#: reach of a closing gripper [m] (the MuJoCo arms' ``grasp_radius_m``)
GRASP_RADIUS_M = 0.05


class RigidShoes:
    """Shoe grasp points that grippers pick up and put down (world frame).

    Args:
        grasp_points_world_m: shoe name -> grasp point (3,) [m], world frame.
        grasp_radius_m: reach of a closing gripper [m].
    """

    def __init__(self, grasp_points_world_m: Mapping[str, ArrayLike], grasp_radius_m: float = GRASP_RADIUS_M) -> None:
        self.positions: dict[str, F64] = {n: check_array(p, f"grasp point of {n!r}", shape=(3,)).copy()
                                          for n, p in grasp_points_world_m.items()}
        self.grasp_radius_m = float(grasp_radius_m)
        #: height of each grasp point as the shoe stands on the (flat) platform [m]
        self._rest_z = {n: float(p[2]) for n, p in self.positions.items()}
        self._held: dict[str, str] = {}  # arm -> shoe
        self._offset: dict[str, F64] = {}  # arm -> shoe grasp point minus gripper position
        self._was_closed: dict[str, bool] = {}

    def held(self, arm: str) -> str | None:
        """The shoe gripper ``arm`` carries (None: none)."""
        return self._held.get(arm)

    def holds(self, arm: str) -> bool:
        return arm in self._held

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, GripperState]) -> Mapping[str, F64]:
        for arm, g in grippers.items():
            closing = g.closed and not self._was_closed.get(arm, False)
            self._was_closed[arm] = g.closed
            if not g.closed and arm in self._held:
                shoe = self._held.pop(arm)  # let go: it drops onto the platform under the gripper
                self.positions[shoe][2] = self._rest_z[shoe]
                self._offset.pop(arm, None)
            elif closing and arm not in self._held:
                free = [n for n in self.positions if n not in self._held.values()]
                if free:
                    d = {n: float(np.linalg.norm(self.positions[n] - g.p_world_m)) for n in free}
                    near = min(d, key=lambda n: d[n])
                    if d[near] <= self.grasp_radius_m:
                        self._held[arm] = near
                        self._offset[arm] = self.positions[near] - g.p_world_m
            if arm in self._held:
                self.positions[self._held[arm]] = g.p_world_m + self._offset[arm]
        return {arm: np.zeros(3) for arm in grippers}

"""Distances between robot links: segment-to-segment distance and the link polylines of an arm.

An arm's links are drawn as a polyline through the origins of the bodies that carry its joints, then
its hand body and the body of its grasp point (all from the robot's own stand-alone model,
:func:`dressbot.robots.model.robot_model`, base frame). :class:`ArmLinkDistance` gives the smallest
distance between the polylines of two arms at any pair of joint vectors, without a world (seed 003
keeps a minimum distance between Baxter's arms on every planned joint path).
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.core.geometry import segment_distances
from dressbot.robots import get_robot
from dressbot.robots.model import robot_model

F64 = NDArray[np.float64]

__all__ = ["ArmLinkDistance", "polyline_distance"]

def polyline_distance(P: ArrayLike, Q: ArrayLike) -> float:
    """Smallest distance between polylines ``P`` (n, 3) and ``Q`` (m, 3) [m] (n, m >= 2)."""
    A = check_array(P, "P", shape=(None, 3))
    B = check_array(Q, "Q", shape=(None, 3))
    if len(A) < 2 or len(B) < 2:
        raise InputError(f"polyline_distance: polylines need >= 2 points, got {len(A)} and {len(B)}")
    d = segment_distances(A[:-1, None], A[1:, None], B[None, :-1], B[None, 1:])
    return float(d.min())


class ArmLinkDistance:
    """Link polylines of a two-armed robot and the distance between them, at any joint vectors.

    Args:
        robot: ``"baxter"`` (a robot with two arms).
        first_link: vertices of each polyline start at this joint's body (0: the first joint's body;
            Baxter's shoulders barely move, seed 003's check starts at the upper elbow, 2).
    """

    def __init__(self, robot: str, first_link: int = 0) -> None:
        self.description = get_robot(robot)
        if len(self.description.arms) != 2:
            raise InputError(f"ArmLinkDistance: {robot} has {len(self.description.arms)} arm(s), needs two")
        self.arm_names: tuple[str, str] = tuple(self.description.arms)  # type: ignore[assignment]
        self.model = robot_model(robot)
        self._data = mujoco.MjData(self.model)
        m = self.model
        self._qadr: dict[str, NDArray[np.int64]] = {}
        self._bodies: dict[str, NDArray[np.int64]] = {}
        for name, arm in self.description.arms.items():
            jids = [m.joint(j).id for j in arm.joint_names]
            if not 0 <= first_link < len(jids):
                raise InputError(f"first_link: expected 0..{len(jids) - 1}, got {first_link}")
            self._qadr[name] = np.array([m.jnt_qposadr[j] for j in jids])
            bodies = [int(m.jnt_bodyid[j]) for j in jids[first_link:]]
            bodies += [int(m.site_bodyid[m.site(arm.hand_site).id]), int(m.site_bodyid[m.site(arm.tip_site).id])]
            self._bodies[name] = np.array(bodies)

    def _set(self, q_by_arm: Mapping[str, ArrayLike]) -> None:
        for name, q in q_by_arm.items():
            if name not in self._qadr:
                raise InputError(f"{self.description.name} has no arm {name!r}; arms: {', '.join(self._qadr)}")
            self._data.qpos[self._qadr[name]] = check_array(q, f"q[{name!r}]", shape=(len(self._qadr[name]),))
        mujoco.mj_kinematics(self.model, self._data)

    def link_points(self, q_by_arm: Mapping[str, ArrayLike]) -> dict[str, F64]:
        """Polyline vertices (k, 3) [m] of each arm, base frame, at joints ``q_by_arm`` (n,) [rad] per arm
        (an arm not named keeps the joints of the previous call, initially zero)."""
        self._set(q_by_arm)
        return {name: self._data.xpos[b].copy() for name, b in self._bodies.items()}

    def distance(self, q_by_arm: Mapping[str, ArrayLike]) -> float:
        """Smallest distance [m] between the two arms' link polylines at joints ``q_by_arm``."""
        pts = self.link_points(q_by_arm)
        a, b = self.arm_names
        return polyline_distance(pts[a], pts[b])

"""The robot-protocol backends the conformance suite runs against, and a test garment.

A new backend (e.g. the ROS adapter against ``dressbot ros serve``) joins the suite by adding a factory
to :data:`FACTORIES`: ``factory(robot_name, seed, safety_config) -> Robot``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from dressbot.control.safety import SafetyConfig
from dressbot.sim import KinematicRobot, MujocoRobot, SceneBuilder


def mujoco_robot(robot: str, seed: int, safety: SafetyConfig) -> Any:
    b = SceneBuilder(floor=False)
    b.add_robot(robot)
    b.safety = safety
    return MujocoRobot(b.build(seed=seed))


def kinematic_robot(robot: str, seed: int, safety: SafetyConfig) -> Any:
    return KinematicRobot(robot, safety=safety, seed=seed)


FACTORIES: dict[str, Callable[[str, int, SafetyConfig], Any]] = {
    "mujoco": mujoco_robot,
    "kinematic": kinematic_robot,
}


class AnchorGarment:
    """A fabric point at ``anchor`` (3,) [m]: a gripper closing within ``radius_m`` of it holds it, and a
    held point pulls the gripper with the constant force ``force_n`` (3,) [N]."""

    def __init__(self, anchor: np.ndarray, force_n: np.ndarray, radius_m: float = 0.03) -> None:
        self.anchor = np.asarray(anchor, dtype=float)
        self.force_n = np.asarray(force_n, dtype=float)
        self.radius_m = radius_m
        self.held: set[str] = set()
        self.calls = 0

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, Any]) -> Mapping[str, np.ndarray]:
        self.calls += 1
        out = {}
        for name, g in grippers.items():
            if not g.closed:
                self.held.discard(name)
            elif name not in self.held and float(np.linalg.norm(g.p_world_m - self.anchor)) <= self.radius_m:
                self.held.add(name)
            out[name] = self.force_n.copy() if name in self.held else np.zeros(3)
        return out

    def holds(self, arm: str) -> bool:
        return arm in self.held

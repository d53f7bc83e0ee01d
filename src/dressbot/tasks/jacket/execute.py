"""The control loop of a jacket step over the robot protocol: the planned moves, watched.

Each group of moving arms goes to its joint goals with the robot's blocking minimum-jerk move
(:meth:`~dressbot.sim.interfaces.Robot.move_joints`: one velocity command per arm and control period,
through the safety monitor, whose force limit stops the robot when the armhole is caught). Once per
control period a watch samples the executed distance between the arms (from the joint states and the
robot's kinematic model, as on a real Baxter) and the arms' estimated end-effector forces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from dressbot.sim.arm_geometry import ArmLinkDistance
from dressbot.sim.interfaces import MoveResult, Robot
from dressbot.tasks.jacket.arm_motion import Schedule

F64 = NDArray[np.float64]

#: the executed arm distance is sampled every this many control periods
DISTANCE_EVERY_PERIODS = 5


class MoveWatch:
    """``should_stop`` of :meth:`Robot.move_joints` that watches a move and never stops it.

    Every control period it records each arm's estimated end-effector force norm (the peak is the
    trial's ``peak_force_n``); every ``every`` periods the distance between the arms' links.

    Args:
        robot: the robot (joint states and wrench estimates through the protocol).
        links: the robot's link geometry.
        every: arm-distance sampling interval [control periods].
    """

    def __init__(self, robot: Robot, links: ArmLinkDistance, every: int = DISTANCE_EVERY_PERIODS) -> None:
        self.robot = robot
        self.links = links
        self.every = every
        self.min_distance_m = math.inf
        self.peak_force_n = {name: 0.0 for name in robot.arms}
        #: largest robot-user contact force [N] (simulator truth, MuJoCo's contacts; 0 without a simulator)
        self.peak_user_contact_n = 0.0
        self._calls = 0

    def __call__(self) -> bool:
        self._calls += 1
        for name, arm in self.robot.arms.items():
            f = arm.estimated_wrench()[:3]
            self.peak_force_n[name] = max(self.peak_force_n[name], float(np.sqrt(f @ f)))
            if self.robot.sim is not None:
                self.peak_user_contact_n = max(self.peak_user_contact_n, self.robot.sim.person_contact_force_n(name))
        if self._calls % self.every == 0:
            d = self.links.distance({n: self.robot.arm(n).q() for n in self.links.arm_names})
            self.min_distance_m = min(self.min_distance_m, d)
        return False


def execute_schedule(robot: Robot, goals: Mapping[str, F64], schedule: Schedule, duration_s: float,
                     watch: MoveWatch | None = None) -> list[MoveResult]:
    """Move the arms of each group of ``schedule`` to ``goals`` (n,) [rad], one group after the other,
    each in a ``duration_s`` [s] minimum-jerk move (the other arms hold).

    Raises:
        SafetyStop: the safety monitor stopped the robot (e.g. the force limit: the armhole is caught).
    """
    out = []
    for movers in schedule:
        out.append(robot.move_joints({n: goals[n] for n in movers}, duration_s=duration_s, should_stop=watch))
    return out

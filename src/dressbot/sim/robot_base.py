"""What every backend of the robot protocol shares: arm lookup, the blocking joint move, the latched stop.

:class:`RobotBase` is a mixin for :class:`~dressbot.sim.interfaces.Robot` implementations (the MuJoCo,
kinematic and ROS backends); a backend sets ``name``, ``arms`` and ``safety`` and adds its clock, base
pose and ``sim``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Generic, TypeVar

from numpy.typing import ArrayLike

from dressbot.control.safety import SafetyMonitor
from dressbot.core.errors import InputError
from dressbot.robots.model import RobotKinematics
from dressbot.sim.interfaces import MoveResult
from dressbot.sim.motion import move_joints

A = TypeVar("A")

#: joint-command timeout of the real robots [s]: Baxter's default ``joint_command_timeout`` (0.2 s) and
#: ``wam_node``'s velocity-command timeout (0.3 s)
COMMAND_TIMEOUT_S = {"baxter": 0.2, "wam": 0.3}
#: default control period [s] (Baxter's SDK examples and the seeds' controllers run at 100 Hz)
CONTROL_PERIOD_S = 0.01


class RobotBase(Generic[A]):
    """Shared protocol methods over ``self.arms`` (name -> arm) and ``self.safety`` (the one monitor)."""

    name: str
    arms: dict[str, A]
    safety: SafetyMonitor

    def _identify(self, robot: str, control_period_s: float) -> None:
        """Set ``kinematics``, ``description``, ``name``, ``control_period_s`` and the real robot's
        ``command_timeout_s`` for robot ``robot`` (``"baxter"``/``"wam"``)."""
        if not control_period_s > 0:
            raise InputError(f"control_period_s: expected > 0, got {control_period_s}")
        self.kinematics = RobotKinematics(robot)
        self.description = self.kinematics.description
        self.name = self.description.name
        self.control_period_s = float(control_period_s)
        self.command_timeout_s = COMMAND_TIMEOUT_S[self.name]

    def arm(self, name: str) -> A:
        """The arm called ``name``."""
        if name not in self.arms:
            raise InputError(f"{self.name} has no arm {name!r}; arms: {', '.join(self.arms)}")
        return self.arms[name]

    def move_joints(self, targets_rad: Mapping[str, ArrayLike], duration_s: float | None = None,
                    should_stop: Callable[[], bool] | None = None) -> MoveResult:
        """Blocking joint move through the velocity path (:func:`dressbot.sim.motion.move_joints`)."""
        return move_joints(self, targets_rad, duration_s, should_stop)  # type: ignore[arg-type]

    def request_stop(self, reason: str = "user_stop", detail: str = "") -> None:
        """Latch a stop of every arm: the next command raises ``SafetyStop``."""
        self.safety.request_stop(reason, detail)

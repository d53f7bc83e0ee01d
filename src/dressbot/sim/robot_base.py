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
from dressbot.sim.interfaces import MoveResult
from dressbot.sim.motion import move_joints

A = TypeVar("A")


class RobotBase(Generic[A]):
    """Shared protocol methods over ``self.arms`` (name -> arm) and ``self.safety`` (the one monitor)."""

    name: str
    arms: dict[str, A]
    safety: SafetyMonitor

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

"""Pieces shared by the served Baxter and WAM: a joint-space goal driven through the velocity interface."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import SafetyStop

F64 = NDArray[np.float64]


class PositionGoal:
    """Moves a simulated arm to a joint goal at bounded joint speeds (Baxter's position mode, the WAM's
    ``moveTo``), through :meth:`SimArm.command_joint_velocities` so the arm's limits still apply.

    The arm first holds where it is; then each tick the servo target advances towards the goal by at
    most ``speed_rad_s * dt`` per joint.

    Args:
        arm: the simulated arm.
        goal_rad: joint goal (n,) [rad] (clipped inside the joint limits).
        speed_rad_s: largest joint speed (n,) or scalar [rad/s].
        margin_rad: distance kept from the joint limits [rad] (the safety monitor's margin).
    """

    def __init__(self, arm: object, goal_rad: ArrayLike, speed_rad_s: ArrayLike, margin_rad: float = 0.01) -> None:
        self.arm = arm
        lim = arm.limits  # type: ignore[attr-defined]
        self._lower = lim.lower_rad + margin_rad
        self._upper = lim.upper_rad - margin_rad
        arm.halt()  # type: ignore[attr-defined]
        self.target = arm.q()  # type: ignore[attr-defined]
        self.speed = np.broadcast_to(np.asarray(speed_rad_s, dtype=float), self.target.shape).copy()
        self.goal = self.target.copy()
        self.update(goal_rad)

    def update(self, goal_rad: ArrayLike) -> None:
        """A new goal (n,) [rad]; the motion continues from the current target."""
        self.goal = np.clip(np.asarray(goal_rad, dtype=float), self._lower, self._upper)

    @property
    def done(self) -> bool:
        return bool(np.all(np.abs(self.goal - self.target) < 1e-12))

    def advance(self, dt_s: float) -> None:
        """Command the velocity that moves the target one tick towards the goal."""
        step = np.clip(self.goal - self.target, -self.speed * dt_s, self.speed * dt_s)
        try:
            applied = self.arm.command_joint_velocities(step / dt_s)  # type: ignore[attr-defined]
        except SafetyStop:
            self.arm.safety.reset()  # type: ignore[attr-defined]
            self.arm.halt()  # type: ignore[attr-defined]
            self.goal = self.target = self.arm.q()  # type: ignore[attr-defined]
            return
        self.target = self.target + applied * dt_s


def apply_velocity(arm: object, qd_rad_s: F64) -> bool:
    """Command ``qd_rad_s`` on a simulated arm through its own limits; a refused command holds the arm
    (the real robots reject it) and clears the monitor, so the robot keeps serving. Returns success."""
    try:
        arm.command_joint_velocities(qd_rad_s)  # type: ignore[attr-defined]
        return True
    except SafetyStop:
        arm.safety.reset()  # type: ignore[attr-defined]
        arm.halt()  # type: ignore[attr-defined]
        return False

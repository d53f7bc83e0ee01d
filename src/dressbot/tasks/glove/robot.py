"""The two arms as the glove primitives drive them: Cartesian velocity commands, estimated forces.

:class:`KinematicDualArm` is the kinematic backend (``robot_backend="kinematic"``; the MuJoCo Baxter is
:class:`~dressbot.tasks.glove.sim_robot.SimDualArm`, same methods): each arm's grasp point integrates the
commanded Cartesian velocity with a per-trial velocity-tracking gain error and white velocity noise; the
garment's force on each gripper is estimated with Gaussian noise and seed 000's deadband filter.
Orientation is held constant by every primitive of the paper, so only positions are modelled; the
joint-space step ``qd = J^+ V`` of eq. (3) is done by the sim backend (``docs/glove.md``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dressbot.control.filters import deadband
from dressbot.tasks.glove.config import RobotModelConfig

F64 = NDArray[np.float64]
ARMS = ("left", "right")


class KinematicDualArm:
    """Two grasp points with velocity control and force estimation.

    ``monitors_force`` is False: the trial checks the true force against the safety limit itself.

    Args:
        start: {"left": (3,), "right": (3,)} initial grasp-point positions [m].
        config: imperfections of the model.
        rng: the trial's robot noise stream.
    """

    monitors_force = False

    def __init__(self, start: dict[str, F64], config: RobotModelConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self.p = {a: np.asarray(start[a], dtype=float).copy() for a in ARMS}
        self.gain = {a: float(1.0 + rng.normal(0.0, config.velocity_gain_sigma)) for a in ARMS}
        self.garment_force_n = {a: np.zeros(3) for a in ARMS}
        self.closed = {a: False for a in ARMS}

    def tip_position(self, arm: str) -> F64:
        return self.p[arm].copy()

    def command_velocity(self, arm: str, v_world_m_s: F64, dt_s: float, max_speed_m_s: float) -> None:
        v = np.asarray(v_world_m_s, dtype=float)
        n = float(np.linalg.norm(v))
        if n > max_speed_m_s:
            v = v * (max_speed_m_s / n)
        noise = self._rng.normal(0.0, self.config.velocity_noise_m_s, size=3)
        self.p[arm] = self.p[arm] + dt_s * (self.gain[arm] * v + noise)

    def close_at(self, arm: str, target: F64) -> None:
        """Close the gripper on the fabric at ``target`` (3,) [m] (the grasp ends where it was aimed)."""
        self.p[arm] = np.asarray(target, dtype=float).copy()
        self.closed[arm] = True

    def advance(self, dt_s: float) -> None:
        """Nothing to integrate: commands move the grasp points immediately."""

    def close(self) -> None:
        """No resources to release."""

    def set_garment_force(self, arm: str, force_on_gripper_n: F64) -> None:
        self.garment_force_n[arm] = np.asarray(force_on_gripper_n, dtype=float).copy()

    def true_applied_force(self, arm: str) -> F64:
        """Force the gripper applies to the garment (= minus the garment's force on it) [N]."""
        return -self.garment_force_n[arm]

    def estimated_force(self, arm: str) -> F64:
        """Estimated applied force (3,) [N]: true + noise, then the deadband filter."""
        c = self.config
        raw = self.true_applied_force(arm) + self._rng.normal(0.0, c.force_noise_n, size=3)
        return deadband(raw, c.deadband_n)

"""End-effector wrench estimation without a wrist force sensor, as on Baxter.

Baxter estimates the endpoint wrench from its series-elastic joint torque sensors: the measured joint
torques minus the torques its model explains (gravity, the arm's own dynamics, its spring and damping
compensation) leave the external joint torques ``tau_ext = J^T F_ext``, mapped back to the end effector
by the (damped) pseudo-inverse of ``J^T`` (seed 000 §III-D: "Baxter robot's forward dynamics model ...
gravity compensation and spring compensation torques, followed by a deadband filter").

The simulator forms the same difference from its own joint torques (``sim.world.SimArm``): whatever the
world pushed on the arm (garment forces, contact with people, props and the world, grasped payloads)
appears in it. The robot's model is not the world's: :meth:`WrenchEstimatorConfig.model_error_nm` adds
the torques the model gets wrong (unmodelled joint friction, a gravity-model error, a payload error), the
estimator adds joint-torque noise, maps the torques back, and applies seed 000's deadband and seed 001's
median filter. Parameters and their sources: docs/foundation.md, "Wrench estimate".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
from numpy.linalg import _umath_linalg
from numpy.typing import NDArray

from dressbot.control.filters import MedianFilter, deadband
from dressbot.core.errors import ConfigError

if TYPE_CHECKING:
    from dressbot.robots.description import RobotDescription

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class WrenchEstimatorConfig:
    """Sensor model of the wrench estimate.

    Attributes:
        torque_noise_nm: standard deviation of the joint-torque noise [N m]. The default 0.1 N m gives an
            endpoint force noise of ~0.3-1 N (std per axis) in typical configurations, the order of
            Baxter's endpoint wrench estimate at rest; the noise grows near singularities, as on the robot.
        deadband_n: seed 000's deadband on the force components [N] (0 disables).
        median_window: seed 001's median filter length [samples] (1 disables).
        damping: maximal damping of the pseudo-inverse of J^T (limits the noise blow-up near singularities,
            where joint-torque noise maps to large endpoint forces).
        damping_sigma: smallest singular value of J below which the damping fades in (above it the
            estimate is unbiased).
        rate_hz: update rate of the estimate [Hz] (Baxter publishes endpoint state at 100 Hz).
        friction_nm: unmodelled Coulomb joint friction [N m]: the actuators overcome it, the model does not
            know it, so a moving arm reads ``-friction * tanh(qd / friction_velocity)`` of spurious external
            torque. Default ``None``: the robot's own value,
            :attr:`dressbot.robots.description.RobotDescription.unmodelled_joint_friction_nm` (Baxter 0, the
            WAM 0.2 N m), filled in by :meth:`for_robot` where a world builds the robot's estimator.
        friction_velocity_rad_s: velocity scale of the friction's smooth sign [rad/s].
        gravity_error_fraction: relative error of the robot's gravity model [-]: the estimate reads
            ``fraction * g(q)`` of the arm's own gravity torques as external. Default 0: we have no source
            for its size on Baxter, and 2 % (a URDF's masses off by a few per cent) reads ~2.5 N at the
            grasp point, half of seed 000's 5 N caught threshold, on its own; it is a studied sensitivity
            (docs/foundation.md), not a default. Needs the arm's gravity torques; the kinematic backend
            has none and leaves it out.
        payload_error_kg: mass error of the gravity/payload compensation at the grasp point [kg]: the
            estimate reads its weight ``m g`` as an external force (0: the grippers' own mass is modelled;
            set it to study an unmodelled payload).
    """

    torque_noise_nm: float = 0.1
    deadband_n: float = 0.0
    median_window: int = 1
    damping: float = 0.05
    damping_sigma: float = 0.15
    rate_hz: float = 100.0
    friction_nm: float | None = None
    friction_velocity_rad_s: float = 0.05
    gravity_error_fraction: float = 0.0
    payload_error_kg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("torque_noise_nm", "deadband_n", "friction_nm", "damping"):
            if name == "friction_nm" and self.friction_nm is None:
                continue
            if not getattr(self, name) >= 0:
                raise ConfigError(f"WrenchEstimatorConfig.{name}: expected >= 0, got {getattr(self, name)}")
        if not self.friction_velocity_rad_s > 0 or not self.rate_hz > 0:
            raise ConfigError("WrenchEstimatorConfig.friction_velocity_rad_s, rate_hz: expected > 0")
        if self.median_window < 1:
            raise ConfigError(f"WrenchEstimatorConfig.median_window: expected >= 1, got {self.median_window}")

    def for_robot(self, robot: RobotDescription) -> WrenchEstimatorConfig:
        """This sensor model with the robot's own unmodelled joint friction where none was chosen."""
        if self.friction_nm is not None:
            return self
        return replace(self, friction_nm=robot.unmodelled_joint_friction_nm)

    def model_error_nm(self, jacobian: F64, qd_rad_s: F64, gravity_nm: F64 | None = None) -> F64:
        """Joint torques (n,) [N m] the robot's model does not explain, read as external.

        Args:
            jacobian: (6, n) Jacobian at the grasp point (world frame).
            qd_rad_s: (n,) joint velocities [rad/s] (friction opposes them).
            gravity_nm: (n,) the arm's gravity torques [N m] (what gravity compensation supplies), or None
                where the backend has no dynamics (the gravity-model error is then left out).
        """
        if self.friction_nm is None:
            raise ConfigError("WrenchEstimatorConfig.friction_nm is unset: resolve it with for_robot(description)")
        tau = np.zeros(jacobian.shape[1])
        if gravity_nm is not None and self.gravity_error_fraction != 0:
            tau += self.gravity_error_fraction * np.asarray(gravity_nm, dtype=float)
        if self.friction_nm > 0:
            tau -= self.friction_nm * np.tanh(np.asarray(qd_rad_s, dtype=float) / self.friction_velocity_rad_s)
        if self.payload_error_kg != 0:
            tau += jacobian[:3].T @ np.array([0.0, 0.0, -9.81 * self.payload_error_kg])
        return tau


class WrenchEstimator:
    """Turns external joint torques into a filtered end-effector wrench estimate (6,) [N, N m]."""

    def __init__(self, config: WrenchEstimatorConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._median = MedianFilter(config.median_window)
        self.wrench = np.zeros(6)
        self.raw = np.zeros(6)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Empty the filters; with ``rng``, draw the sensor noise from it from now on (a restarted stream)."""
        self._median.reset()
        self.wrench = np.zeros(6)
        self.raw = np.zeros(6)
        if rng is not None:
            self._rng = rng

    def update(self, jacobian: F64, tau_ext_nm: F64, n_samples: int = 1) -> F64:
        """Take ``n_samples`` sensor samples at ``J`` (6, n) with true external joint torques (n,) [N m].

        Several samples (each with its own noise) are taken when the simulator advanced several sensor
        periods since the estimate was last read; they all pass through the filters in order.
        """
        c = self.config
        k = max(1, n_samples)
        shape = (k, tau_ext_nm.shape[0])
        if c.torque_noise_nm > 0:
            tau = tau_ext_nm + self._rng.normal(0.0, c.torque_noise_nm, size=shape)
        else:
            tau = np.broadcast_to(tau_ext_nm, shape)
        # F = (J J^T + lambda^2 I)^-1 J tau  (damped least-squares inverse of J^T)
        A = jacobian @ jacobian.T
        s_min = math.sqrt(max(float(_eigvalsh(A)[0]), 0.0))
        if s_min < c.damping_sigma:
            A.flat[:: A.shape[0] + 1] += c.damping**2 * (1.0 - (s_min / c.damping_sigma) ** 2)
        F_all = _solve(A, jacobian @ tau.T).T  # (k, 6)
        deadband_n = c.deadband_n
        median = self._median
        for F in F_all:
            self.raw = F
            if deadband_n > 0:
                F = F.copy()
                F[:3] = deadband(F[:3], deadband_n)
            self.wrench = median.update(F)
        return self.wrench


def _eigvalsh(A: F64) -> F64:
    """``np.linalg.eigvalsh(A)`` for a real symmetric (m, m) matrix: numpy's own LAPACK kernel called
    without the wrapper's checks (the same numbers; the wrapper cost more than the 6 x 6 arithmetic at the
    sensor rate). A failed convergence (NaN) goes through numpy, which raises its LinAlgError."""
    w: F64 = _umath_linalg.eigvalsh_lo(A, signature="d->d")
    return w if math.isfinite(float(w[0])) else np.asarray(np.linalg.eigvalsh(A), dtype=np.float64)


def _solve(A: F64, B: F64) -> F64:
    """``np.linalg.solve(A, B)`` for real (m, m) and (m, k), numpy's kernel without the wrapper (as
    :func:`_eigvalsh`); a singular ``A`` (non-finite result) goes through numpy, which raises."""
    X: F64 = _umath_linalg.solve(A, B, signature="dd->d")
    return X if np.isfinite(X).all() else np.asarray(np.linalg.solve(A, B), dtype=np.float64)

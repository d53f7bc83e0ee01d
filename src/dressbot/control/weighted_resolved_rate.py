"""Weighted resolved-rate control: seed 000 eq. (1) with task-space row weights (the T-shirt's tracker).

``qd = (W J)^+ W v``, ``v = K ([P_d, R_d] - [P, R]) + v_ff``: the 6-D pose error (position [m],
rotation vector [rad], world frame) times a diagonal gain ``K`` [1/s], plus a feed-forward path velocity,
is mapped to joint velocities by the damped least-squares pseudo-inverse of the row-weighted Jacobian.
Where the arm can realise the whole twist (``J`` of full row rank, away from singularities) the weights
change nothing and every error component decays as ``e(t) = e0 exp(-K t)``; where it cannot (a singular or
under-actuated arm, a joint at its limit), the least squares gives up the rows of small weight first — with
the orientation rows weighted 0.5, the position is tracked first (seed 001 tracks a position trajectory
and keeps the taught orientation).

A controller here is a small frozen object over explicit state: :meth:`WeightedResolvedRate.command`
takes a :class:`TipState` (read from any robot-protocol arm with :meth:`TipState.from_arm`) and a
:class:`PoseTarget`, and returns the joint velocities to send with ``Arm.command_joint_velocities``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from dressbot.control.resolved_rate import cap_twist, damped_pinv, pose_error
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


class _PoseLike(Protocol):
    @property
    def p(self) -> F64: ...

    @property
    def R(self) -> F64: ...


class _ArmLike(Protocol):
    def tip_pose(self) -> _PoseLike: ...

    def jacobian(self) -> F64: ...


class TipState(NamedTuple):
    """What a task-space controller reads of one arm (world frame).

    Attributes:
        p_world_m: grasp-point position (3,) [m].
        R_world: grasp-point orientation (3, 3).
        jacobian: geometric Jacobian (6, n) of the grasp point, rows [linear; angular].
    """

    p_world_m: F64
    R_world: F64
    jacobian: F64

    @classmethod
    def from_arm(cls, arm: _ArmLike) -> TipState:
        """The state of a robot-protocol :class:`~dressbot.sim.interfaces.Arm` now."""
        pose = arm.tip_pose()
        return cls(pose.p, pose.R, arm.jacobian())


class PoseTarget(NamedTuple):
    """A desired grasp-point pose (world frame) with an optional feed-forward velocity.

    Attributes:
        p_world_m: desired position (3,) [m].
        R_world: desired orientation (3, 3).
        v_ff: feed-forward linear velocity (3,) [m/s] or twist (6,) [m/s; rad/s] (e.g. the path
            velocity), added after the speed caps; None for none.
    """

    p_world_m: F64
    R_world: F64
    v_ff: F64 | None = None


def _six(value: float | tuple[float, ...], name: str) -> F64:
    a = np.broadcast_to(np.asarray(value, dtype=float), (6,)) if np.ndim(value) == 0 else np.asarray(value, float)
    if a.shape != (6,) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise InputError(f"{name}: expected one non-negative number or six, got {value!r}")
    return np.array(a, dtype=float)


@dataclass(frozen=True)
class WeightedResolvedRate:
    """Seed 000 eq. (1) with a diagonal gain, task-space row weights and speed caps.

    Args:
        gain_per_s: diagonal of K (6,) [1/s] (linear x3, angular x3) or one number for all axes.
        weights: row weights W (6,) of the least squares [-]; all equal gives the plain eq. (1).
        damping: maximal damping factor of the pseudo-inverse near singularities
            (:func:`~dressbot.control.resolved_rate.damped_pinv`).
        max_linear_speed_m_s: cap on the feedback part of the commanded tip speed [m/s] (None: no cap).
        max_angular_speed_rad_s: cap on the feedback part of the angular speed [rad/s] (None: no cap), so
            that a large orientation error cannot saturate the joint speed limits and stall the position.
    """

    gain_per_s: float | tuple[float, ...] = 2.0
    weights: float | tuple[float, ...] = 1.0
    damping: float = 0.05
    max_linear_speed_m_s: float | None = None
    max_angular_speed_rad_s: float | None = None
    _K: F64 = field(init=False, repr=False, compare=False)
    _W: F64 = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        K = _six(self.gain_per_s, "gain_per_s")
        W = _six(self.weights, "weights")
        if not np.any(W > 0):
            raise InputError("weights: at least one row weight must be > 0")
        if not self.damping >= 0:
            raise InputError(f"damping: expected >= 0, got {self.damping}")
        object.__setattr__(self, "_K", K)  # validated arrays, computed once (the loop runs at 100 Hz)
        object.__setattr__(self, "_W", W)

    def twist(self, state: TipState, target: PoseTarget) -> F64:
        """Task-space velocity (6,) [m/s; rad/s]: capped ``K e`` plus the feed-forward."""
        p_des = np.asarray(target.p_world_m, dtype=float)
        R_des = np.asarray(target.R_world, dtype=float)
        if p_des.shape != (3,) or R_des.shape != (3, 3):
            raise InputError(f"target: expected p_world_m (3,) and R_world (3, 3), got {p_des.shape} and "
                             f"{R_des.shape}")
        e = pose_error(p_des, R_des, np.asarray(state.p_world_m, dtype=float), np.asarray(state.R_world, dtype=float))
        v = cap_twist(self._K * e, self.max_linear_speed_m_s, self.max_angular_speed_rad_s)
        if target.v_ff is not None:
            ff = np.asarray(target.v_ff, dtype=float)
            if ff.shape == (3,):
                v[:3] += ff
            elif ff.shape == (6,):
                v += ff
            else:
                raise InputError(f"target.v_ff: expected shape (3,) or (6,), got {ff.shape}")
        return v

    def command(self, state: TipState, target: PoseTarget) -> F64:
        """Joint velocities (n,) [rad/s] driving the grasp point towards ``target``: ``(W J)^+ W v``."""
        J = np.asarray(state.jacobian, dtype=float)
        if J.ndim != 2 or J.shape[0] != 6:
            raise InputError(f"state.jacobian: expected shape (6, n), got {J.shape}")
        W = self._W
        return damped_pinv(W[:, None] * J, self.damping) @ (W * self.twist(state, target))


__all__ = ["PoseTarget", "TipState", "WeightedResolvedRate"]

"""The one safety monitor every arm command passes through.

It enforces, in this order: a latched stop (user "stop"/"abort", or a previous trip), the per-end-effector
force limit (the task's limit, and on contact with a person at most the ISO/TS 15066 quasi-static limit of
the touched body region), the Cartesian workspace box of the grasp point, joint position limits (no motion further
past a limit) and joint velocity limits (uniform scaling, so the direction of motion is kept).
A trip raises :class:`~dressbot.core.errors.SafetyStop` with a machine-readable reason and latches: the
arm holds its position until :meth:`SafetyMonitor.reset` is called.

Pure numpy: the simulator's arms and real-robot adapters share it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import SafetyStop
from dressbot.robots.description import ArmDescription

F64 = NDArray[np.float64]

#: Maximum permissible force of quasi-static (clamping) contact per body region [N]: ISO/TS 15066:2016,
#: Annex A, Table A.2 ("Biomechanical limits"), one value per body region (the region's specific areas
#: share it). Keys are ``dressbot.humans.body_regions.REGIONS``.
ISO_TS_15066_QUASI_STATIC_FORCE_N: Mapping[str, float] = {
    "skull_forehead": 130.0,
    "face": 65.0,
    "neck": 150.0,
    "back_shoulders": 210.0,
    "chest": 140.0,
    "abdomen": 110.0,
    "pelvis": 180.0,
    "upper_arm_elbow": 150.0,
    "lower_arm_wrist": 160.0,
    "hand_finger": 140.0,
    "thigh_knee": 220.0,
    "lower_leg": 130.0,
}


@dataclass(frozen=True)
class SafetyConfig:
    """Safety limits.

    Attributes:
        force_limit_n: stop when the estimated end-effector force norm exceeds this [N] (None: off).
        body_region_limits: while the arm touches a person, also stop when the estimated force exceeds the
            ISO/TS 15066 quasi-static limit of the touched body region
            (:data:`ISO_TS_15066_QUASI_STATIC_FORCE_N`, the lowest of several touched regions): the outer
            bound that holds whatever ``force_limit_n`` a task sets, or with ``force_limit_n=None``.
        workspace_min, workspace_max: axis-aligned box for the grasp point, world frame [m] (None: off).
        velocity_scale: fraction of the joint velocity limits allowed (0 < s <= 1).
        position_margin_rad: keep this far inside the joint limits [rad].
    """

    force_limit_n: float | None = 40.0
    body_region_limits: bool = True
    workspace_min: tuple[float, float, float] | None = None
    workspace_max: tuple[float, float, float] | None = None
    velocity_scale: float = 1.0
    position_margin_rad: float = 0.01


@dataclass
class SafetyEvent:
    """A trip of the monitor."""

    time_s: float
    arm: str
    reason: str  # "force_limit" | "body_region_limit" | "workspace" | "user_stop" | "user_abort" | ...
    detail: str


@dataclass
class SafetyMonitor:
    """Checks and limits joint velocity commands for the arms of one robot.

    Args:
        config: the limits.
        lower_rad, upper_rad, velocity_limit_rad_s: per-arm joint limit vectors, keyed by arm name.
    """

    config: SafetyConfig
    lower_rad: dict[str, F64]
    upper_rad: dict[str, F64]
    velocity_limit_rad_s: dict[str, F64]
    events: list[SafetyEvent] = field(default_factory=list)
    _stopped: dict[str, SafetyEvent] = field(default_factory=dict)
    _request: tuple[str, str] | None = None
    _cache: dict[str, tuple[list[float], list[float], list[float]]] = field(default_factory=dict)

    @classmethod
    def for_arms(cls, config: SafetyConfig, arms: Mapping[str, ArmDescription]) -> SafetyMonitor:
        """The monitor of a robot's arms, with the joint limits of their descriptions."""
        return cls(config,
                   lower_rad={n: np.array([j.lower_rad for j in a.joints]) for n, a in arms.items()},
                   upper_rad={n: np.array([j.upper_rad for j in a.joints]) for n, a in arms.items()},
                   velocity_limit_rad_s={n: np.array([j.velocity_limit_rad_s for j in a.joints])
                                         for n, a in arms.items()})

    def _bounds(self, arm: str) -> tuple[list[float], list[float], list[float]]:
        """Position bounds inside the margin and the inverse of the allowed speeds, per arm (cached)."""
        b = self._cache.get(arm)
        if b is None:
            c = self.config
            b = ((self.lower_rad[arm] + c.position_margin_rad).tolist(),
                 (self.upper_rad[arm] - c.position_margin_rad).tolist(),
                 (1.0 / (c.velocity_scale * self.velocity_limit_rad_s[arm])).tolist())
            self._cache[arm] = b
        return b

    def request_stop(self, reason: str = "user_stop", detail: str = "") -> None:
        """Latch a stop of every arm at the next command (e.g. the user said "stop" or pressed abort)."""
        self._request = (reason, detail)

    def reset(self) -> None:
        """Clear latched stops (after the cause was dealt with)."""
        self._stopped.clear()
        self._request = None

    def stopped(self, arm: str) -> SafetyEvent | None:
        """The event that stopped ``arm``, if it is stopped."""
        return self._stopped.get(arm)

    def _trip(self, time_s: float, arm: str, reason: str, detail: str) -> SafetyStop:
        ev = SafetyEvent(time_s, arm, reason, detail)
        self.events.append(ev)
        self._stopped[arm] = ev
        return SafetyStop(f"safety stop of arm '{arm}' ({reason}): {detail}", reason=reason)

    def filter(
        self, arm: str, time_s: float, q_rad: F64, qd_cmd: F64, p_tip_world: F64, force_n: F64,
        contact_regions: Sequence[str] = (),
    ) -> F64:
        """Return the joint velocity command allowed for ``arm``; raise SafetyStop on a trip.

        Args:
            arm: arm name.
            time_s: current time [s].
            q_rad: joint positions (n,) [rad].
            qd_cmd: requested joint velocities (n,) [rad/s].
            p_tip_world: grasp-point position (3,) [m].
            force_n: estimated end-effector force (3,) [N].
            contact_regions: ISO/TS 15066 body regions of a person the arm touches now (empty: no
                person contact). The force checked is still ``force_n``, the sensed estimate.
        """
        if arm in self._stopped:
            ev = self._stopped[arm]
            raise SafetyStop(f"arm '{arm}' is stopped ({ev.reason}): {ev.detail}", reason=ev.reason)
        if self._request is not None:
            reason, detail = self._request
            for name in self.lower_rad:
                if name not in self._stopped:
                    self.events.append(SafetyEvent(time_s, name, reason, detail))
                    self._stopped[name] = self.events[-1]
            raise SafetyStop(f"stop requested ({reason}) {detail}".strip(), reason=reason)
        c = self.config
        f = math.sqrt(float(force_n[0] ** 2 + force_n[1] ** 2 + force_n[2] ** 2))
        if c.force_limit_n is not None and f > c.force_limit_n:
            raise self._trip(time_s, arm, "force_limit", f"|F| = {f:.1f} N > {c.force_limit_n:.1f} N")
        if contact_regions and c.body_region_limits:
            region = min(contact_regions, key=lambda r: ISO_TS_15066_QUASI_STATIC_FORCE_N[r])
            limit = ISO_TS_15066_QUASI_STATIC_FORCE_N[region]
            if f > limit:
                raise self._trip(time_s, arm, "body_region_limit",
                                 f"|F| = {f:.1f} N > {limit:.0f} N on the {region} (ISO/TS 15066 Table A.2)")
        # pure Python over the joints: for 7 values this is several times cheaper than numpy's per-call cost
        qd = np.asarray(qd_cmd, dtype=float).tolist()
        if not all(map(math.isfinite, qd)):
            raise self._trip(time_s, arm, "invalid_command", "non-finite joint velocity command")
        if c.workspace_min is not None and c.workspace_max is not None:
            p = np.asarray(p_tip_world, dtype=float).tolist()
            if any(v < lo or v > hi for v, lo, hi in zip(p, c.workspace_min, c.workspace_max, strict=True)):
                raise self._trip(time_s, arm, "workspace", f"grasp point {np.round(p_tip_world, 3)} outside "
                                 f"[{np.asarray(c.workspace_min)}, {np.asarray(c.workspace_max)}]")
        lower, upper, inv_vmax = self._bounds(arm)
        ratio = 0.0
        for i, (v, q) in enumerate(zip(qd, np.asarray(q_rad, dtype=float).tolist(), strict=True)):
            if (v < 0.0 and q <= lower[i]) or (v > 0.0 and q >= upper[i]):  # no motion further past a limit
                qd[i] = v = 0.0
            ratio = max(ratio, abs(v) * inv_vmax[i])
        if ratio > 1.0:  # uniform scaling keeps the direction of motion
            return np.array(qd) / ratio
        return np.array(qd)

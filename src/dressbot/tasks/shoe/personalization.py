"""Robot personalisation (seed 002, §III): pointing calibration (Algorithm 1) and delivery adjustment
(Algorithm 2), and the per-user profile that stores both.

Algorithm 1 (pointing calibration): the user points at the four shoes in a set order; for each, the
user angle theta^u (elbow->wrist direction) and the corrected angle theta^c (elbow->shoe direction) are
recorded; a least-squares line ``theta^c = A theta^u + B`` (eq. (8)) is fitted; afterwards every
pointing angle is corrected with it. Without calibration A = 1, B = 0.

Algorithm 2 (position adjustment): "move {direction}" starts moving the delivery offset in that
direction until "stop"; repeated until "that's ok"; the offsets never leave the safety limits
d_xy in (0.2, 0.6) m and d_z in (0, 0.5) m.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from dressbot.core.errors import InputError
from dressbot.hri.grammar import DIRECTIONS
from dressbot.hri.pointing import (
    corrected_target,
    elevation_angle,
    pointing_target,
    shoe_angle,
    target_from_angles,
    user_angle,
    wrap_angle,
)
from dressbot.tasks.shoe.config import DeliveryConfig
from dressbot.usermodel.store import LoadedProfile, ProfileStore

#: profile namespace and schema version of the shoe assistant
NAMESPACE = "shoe"
SCHEMA_VERSION = 1
#: payload fields written by a calibration and by an adjustment
CALIBRATION_FIELDS: tuple[str, ...] = ("A", "B_rad", "ref_rad", "elev_A", "elev_B_rad", "use_elevation",
                                       "calibrated")
OFFSET_FIELDS: tuple[str, ...] = ("d_xy_m", "d_z_m", "adjusted")


@dataclass(frozen=True)
class Calibration:
    """Linear pointing correction of eq. (8).

    Attributes:
        a: gain A (1 without calibration).
        b_rad: offset B [rad] (0 without calibration).
        ref_rad: branch of the angles: theta^u is taken in (ref - pi, ref + pi] before applying the
            line, the branch the fit used (0: the paper's (-pi, pi]).
    """

    a: float = 1.0
    b_rad: float = 0.0
    ref_rad: float = 0.0
    elev_a: float = 1.0
    elev_b_rad: float = 0.0
    use_elevation: bool = False

    def correct(self, theta_u_rad: float) -> float:
        """Seed 002, Algorithm 1 line 14 / eq. (8): theta^c = A theta^u + B [rad], wrapped to (-pi, pi]."""
        u = self.ref_rad + wrap_angle(theta_u_rad - self.ref_rad)
        return wrap_angle(self.a * u + self.b_rad)

    def correct_elevation(self, phi_u_rad: float) -> float:
        """Extension beyond the paper: phi^c = C phi^u + D [rad] (``elev_a`` = C, ``elev_b_rad`` = D)."""
        return self.elev_a * phi_u_rad + self.elev_b_rad

    def target(self, p_e: Any, p_w: Any, h_m: float) -> tuple[float, float, np.ndarray]:
        """(theta^u, theta^c, corrected target (3,)) of one gesture (robot frame [m]).

        Paper (``use_elevation`` False): eq. (2) target, eq. (8) angle, eqs. (9)-(10) at the raw distance.
        Extension (True): the azimuth of eq. (8) and the corrected elevation set the ray from the elbow,
        which meets the shoe plane (``hri.pointing.target_from_angles``); the raw forearm ray need not
        meet the plane at all.

        Raises:
            PerceptionError: the (raw or corrected) ray does not meet the shoe plane.
        """
        th_u = user_angle(p_e, p_w)
        th_c = self.correct(th_u)  # seed 002, eq. (8)
        if self.use_elevation:
            phi_c = self.correct_elevation(elevation_angle(p_e, p_w))
            return th_u, th_c, target_from_angles(p_e, th_c, phi_c, h_m)
        p_t = pointing_target(p_e, p_w, h_m)  # eqs. (1)-(2)
        return th_u, th_c, corrected_target(p_e, p_t, th_c, h_m)  # eqs. (9)-(10)


def _unwrap_near(angles: np.ndarray, ref: float) -> np.ndarray:
    return ref + np.array([wrap_angle(float(a) - ref) for a in angles])


def fit_calibration(theta_u_rad: Sequence[float], theta_c_rad: Sequence[float]) -> Calibration:
    """Algorithm 1 line 12: least-squares line theta^c = A theta^u + B through the calibration pairs.

    Angles near ±pi (a user facing -x points at angles around pi) are unwrapped about their circular
    mean first, so the fit does not see a 2 pi jump.

    Args:
        theta_u_rad: (n,) user angles [rad], n >= 2.
        theta_c_rad: (n,) corrected (true) angles [rad].

    Raises:
        InputError: fewer than two pairs, or all user angles equal.
    """
    u = np.asarray(theta_u_rad, dtype=float)
    c = np.asarray(theta_c_rad, dtype=float)
    if u.shape != c.shape or u.ndim != 1 or len(u) < 2:
        raise InputError(f"calibration: need >= 2 angle pairs of equal length, got {u.shape} and {c.shape}")
    ref = math.atan2(float(np.mean(np.sin(np.r_[u, c]))), float(np.mean(np.cos(np.r_[u, c]))))
    u = _unwrap_near(u, ref)
    c = _unwrap_near(c, ref)
    if float(np.ptp(u)) < 1e-6:
        raise InputError("calibration: all pointing angles are equal, cannot fit a line")
    a, b = np.polyfit(u, c, 1)  # seed 002, eq. (8) by linear regression
    return Calibration(float(a), float(b), float(ref))


def fit_elevation(phi_u_rad: Sequence[float], phi_c_rad: Sequence[float]) -> tuple[float, float]:
    """Extension beyond seed 002: least-squares line phi^c = C phi^u + D through the elevation pairs, the
    same form as eq. (8) (elevations stay far from +-pi/2, no unwrapping). Returns (C, D [rad]).

    Raises:
        InputError: fewer than two pairs, or all user elevations equal.
    """
    u = np.asarray(phi_u_rad, dtype=float)
    c = np.asarray(phi_c_rad, dtype=float)
    if u.shape != c.shape or u.ndim != 1 or len(u) < 2:
        raise InputError(f"elevation calibration: need >= 2 pairs of equal length, got {u.shape} and {c.shape}")
    if float(np.ptp(u)) < 1e-6:
        raise InputError("elevation calibration: all elevations are equal, cannot fit a line")
    a, b = np.polyfit(u, c, 1)
    return float(a), float(b)


class CalibrationRoutine:
    """Algorithm 1 as a step-by-step routine: the shoes in order, one pointing sample each."""

    def __init__(self, order: Sequence[str]) -> None:
        self.order = tuple(order)
        self.user_angles: list[float] = []
        self.corrected_angles: list[float] = []
        self.user_elevations: list[float] = []
        self.corrected_elevations: list[float] = []

    @property
    def next_shoe(self) -> str | None:
        """The shoe the user should point at next (None when done)."""
        i = len(self.user_angles)
        return self.order[i] if i < len(self.order) else None

    def add(self, theta_u_rad: float, theta_c_rad: float, phi_u_rad: float | None = None,
            phi_c_rad: float | None = None) -> None:
        """Record the pair of the current shoe (Algorithm 1 lines 7-10), and for the elevation extension
        the elevations of the elbow->wrist ray and of the elbow->shoe line."""
        if self.next_shoe is None:
            raise InputError("calibration: all shoes are already recorded")
        self.user_angles.append(float(theta_u_rad))
        self.corrected_angles.append(float(theta_c_rad))
        if phi_u_rad is not None and phi_c_rad is not None:
            self.user_elevations.append(float(phi_u_rad))
            self.corrected_elevations.append(float(phi_c_rad))

    def add_gesture(self, p_e: Any, p_w: Any, p_s: Any) -> None:
        """:meth:`add` from the elbow, wrist and shoe positions (robot frame [m])."""
        self.add(user_angle(p_e, p_w), shoe_angle(p_e, p_s), elevation_angle(p_e, p_w), elevation_angle(p_e, p_s))

    @property
    def done(self) -> bool:
        return self.next_shoe is None

    def result(self) -> Calibration:
        """Algorithm 1 line 12; plus the elevation line of the extension when its pairs were recorded
        (stored, applied only with ``use_elevation``)."""
        cal = fit_calibration(self.user_angles, self.corrected_angles)
        if len(self.user_elevations) == len(self.user_angles):
            ea, eb = fit_elevation(self.user_elevations, self.corrected_elevations)
            cal = replace(cal, elev_a=ea, elev_b_rad=eb)
        return cal


#: unit steps (d_xy, d_z) of each direction: "forward" moves the shoe towards the user (smaller d_xy)
DIRECTION_STEPS: dict[str, tuple[float, float]] = {
    "forward": (-1.0, 0.0),
    "back": (1.0, 0.0),
    "up": (0.0, 1.0),
    "down": (0.0, -1.0),
}


@dataclass(frozen=True)
class DeliveryOffset:
    """The personal delivery offsets of eq. (7).

    Attributes:
        d_xy_m: distance from the ankle in the xy plane along the knee->ankle axis [m].
        d_z_m: height above the ankle [m].
    """

    d_xy_m: float = 0.4
    d_z_m: float = 0.5


class Adjustment:
    """Algorithm 2: move the delivery offset in a direction until "stop", within the safety limits.

    Time-based: :meth:`advance` moves the offset at ``config.adjust_speed_m_s`` for ``dt_s``.

    Args:
        start: initial offsets.
        config: limits and speed.
    """

    def __init__(self, start: DeliveryOffset, config: DeliveryConfig | None = None) -> None:
        self.config = config or DeliveryConfig()
        self.offset = self.clamp(start)
        self.direction: str | None = None
        self.at_limit = False

    def clamp(self, off: DeliveryOffset) -> DeliveryOffset:
        """The offset clipped into the safety limits."""
        lo, hi = self.config.d_xy_limits_m
        zlo, zhi = self.config.d_z_limits_m
        return DeliveryOffset(min(max(off.d_xy_m, lo), hi), min(max(off.d_z_m, zlo), zhi))

    def start(self, direction: str) -> None:
        """Algorithm 2 lines 3-4: the user said "move {direction}"."""
        if direction not in DIRECTION_STEPS:
            raise InputError(f"direction: {direction!r} is not one of {', '.join(DIRECTIONS)}")
        self.direction = direction
        self.at_limit = False

    def stop(self) -> None:
        """Algorithm 2 line 5: the user said "stop"."""
        self.direction = None

    def advance(self, dt_s: float) -> DeliveryOffset:
        """Algorithm 2 line 6 for ``dt_s`` seconds; stops at a safety limit (sets :attr:`at_limit`)."""
        if self.direction is None or dt_s <= 0:
            return self.offset
        sx, sz = DIRECTION_STEPS[self.direction]
        step = self.config.adjust_speed_m_s * dt_s
        want = DeliveryOffset(self.offset.d_xy_m + sx * step, self.offset.d_z_m + sz * step)
        got = self.clamp(want)
        if got != want:
            self.at_limit = True
            self.direction = None
        self.offset = got
        return got

    def time_to_limit_s(self) -> float:
        """Time until the current direction hits its limit [s] (inf when not moving)."""
        if self.direction is None:
            return math.inf
        sx, sz = DIRECTION_STEPS[self.direction]
        lo, hi = self.config.d_xy_limits_m
        zlo, zhi = self.config.d_z_limits_m
        v = self.config.adjust_speed_m_s
        if sx < 0:
            return (self.offset.d_xy_m - lo) / v
        if sx > 0:
            return (hi - self.offset.d_xy_m) / v
        if sz > 0:
            return (zhi - self.offset.d_z_m) / v
        return (self.offset.d_z_m - zlo) / v


@dataclass(frozen=True)
class ShoeProfile:
    """What the shoe assistant remembers about a user.

    Attributes:
        calibration: pointing correction (A, B).
        offset: delivery offsets (d_xy, d_z).
        calibrated: A, B come from a calibration.
        adjusted: the offsets come from an adjustment.
        changed_at: payload fields this session changed, with when (Unix time [s]); :func:`save_profile`
            merges only these into the store, so a concurrent session's other changes survive.
    """

    calibration: Calibration = Calibration()
    offset: DeliveryOffset = DeliveryOffset()
    calibrated: bool = False
    adjusted: bool = False
    changed_at: Mapping[str, float] = field(default_factory=dict, compare=False)

    def to_payload(self) -> dict[str, Any]:
        return {
            "A": self.calibration.a,
            "B_rad": self.calibration.b_rad,
            "ref_rad": self.calibration.ref_rad,
            "elev_A": self.calibration.elev_a,
            "elev_B_rad": self.calibration.elev_b_rad,
            "use_elevation": self.calibration.use_elevation,
            "d_xy_m": self.offset.d_xy_m,
            "d_z_m": self.offset.d_z_m,
            "calibrated": self.calibrated,
            "adjusted": self.adjusted,
        }

    @classmethod
    def from_payload(cls, payload: dict[str, Any], config: DeliveryConfig | None = None) -> ShoeProfile:
        """Validate a stored payload (numbers finite, offsets within the safety limits)."""
        cfg = config or DeliveryConfig()
        try:
            a, b = float(payload["A"]), float(payload["B_rad"])
            dxy, dz = float(payload["d_xy_m"]), float(payload["d_z_m"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"shoe profile: missing or non-numeric field ({exc})") from None
        if not all(math.isfinite(v) for v in (a, b, dxy, dz)):
            raise InputError("shoe profile: non-finite value")
        lo, hi = cfg.d_xy_limits_m
        zlo, zhi = cfg.d_z_limits_m
        if not (lo <= dxy <= hi and zlo <= dz <= zhi):
            raise InputError(f"shoe profile: offsets d_xy={dxy}, d_z={dz} outside the safety limits")
        ref = float(payload.get("ref_rad", 0.0))
        try:
            ea, eb = float(payload.get("elev_A", 1.0)), float(payload.get("elev_B_rad", 0.0))
        except (TypeError, ValueError) as exc:
            raise InputError(f"shoe profile: non-numeric elevation calibration ({exc})") from None
        if not (math.isfinite(ea) and math.isfinite(eb)):
            raise InputError("shoe profile: non-finite elevation calibration")
        cal = Calibration(a, b, ref, ea, eb, bool(payload.get("use_elevation", False)))
        return cls(cal, DeliveryOffset(dxy, dz), bool(payload.get("calibrated", False)),
                   bool(payload.get("adjusted", False)))

    def _stamped(self, fields: tuple[str, ...]) -> dict[str, float]:
        now = time.time()
        return {**self.changed_at, **dict.fromkeys(fields, now)}

    def with_calibration(self, cal: Calibration) -> ShoeProfile:
        return replace(self, calibration=cal, calibrated=True, changed_at=self._stamped(CALIBRATION_FIELDS))

    def with_offset(self, off: DeliveryOffset) -> ShoeProfile:
        return replace(self, offset=off, adjusted=True, changed_at=self._stamped(OFFSET_FIELDS))


def default_profile(config: DeliveryConfig | None = None) -> ShoeProfile:
    """A = 1, B = 0 and the paper's offsets."""
    cfg = config or DeliveryConfig()
    return ShoeProfile(Calibration(), DeliveryOffset(cfg.d_xy_m, cfg.d_z_m))


def load_profile(
    store: ProfileStore, user: str, config: DeliveryConfig | None = None
) -> tuple[ShoeProfile, str | None]:
    """The user's stored profile, or the defaults plus the reason (unknown, corrupt or invalid).

    Raises:
        NewerSchemaError: the stored profile was written by a newer dressbot (never replaced by defaults).
    """
    default = default_profile(config)
    got: LoadedProfile = store.load_or_default(user, NAMESPACE, default.to_payload(), SCHEMA_VERSION)
    try:
        return ShoeProfile.from_payload(got.payload, config), got.message
    except InputError as exc:
        return default, f"{exc}; using defaults"


def save_profile(store: ProfileStore, user: str, profile: ShoeProfile,
                 config: DeliveryConfig | None = None) -> ShoeProfile:
    """Merge the fields this session changed (``profile.changed_at``) into the stored profile, in one
    transaction; a profile without recorded changes is stored whole. Returns the merged profile.

    Raises:
        NewerSchemaError: the stored profile has a newer schema (it is left untouched).
    """
    payload = profile.to_payload()
    fields = profile.changed_at or dict.fromkeys(payload, time.time())
    stored = store.merge(user, NAMESPACE, {k: payload[k] for k in fields}, SCHEMA_VERSION, changed_at=dict(fields))
    try:
        merged = ShoeProfile.from_payload({**default_profile(config).to_payload(), **stored.payload}, config)
    except InputError:
        return profile
    return replace(merged, changed_at=dict(profile.changed_at))

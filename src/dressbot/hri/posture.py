"""Dressing-posture recognition from hip, knee and ankle (seed 002, §II-C5, Fig. 4).

"The leg is considered to be extended when the ankle joint passes the perpendicular axis of the femur
bone by more than 0.05 m with respect to the knee joint." With the shank hanging down (knee bent at a
right angle) the ankle lies on the line through the knee perpendicular to the femur; extending the knee
moves the ankle forward along the femur direction. The extension measure is therefore the signed
distance of the ankle beyond that perpendicular axis::

    e = (p_ankle - p_knee) . (p_knee - p_hip) / |p_knee - p_hip|

and the leg counts as extended when ``e > 0.05 m``. The recogniser is evaluated at the skeleton rate
(10 Hz) and keeps its last decision while the joints are not tracked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.checks import check_vector
from dressbot.core.errors import PerceptionError


@dataclass(frozen=True)
class PostureConfig:
    """Posture-recognition parameters.

    Attributes:
        extension_threshold_m: ankle beyond the femur's perpendicular axis at the knee [m] (paper: 0.05).
        rate_hz: evaluation rate [Hz] (paper: 10).
        confirm_frames: consecutive frames a new posture must hold before it is reported (chosen: 3,
            i.e. 0.3 s at 10 Hz, against single noisy frames).
    """

    extension_threshold_m: float = 0.05
    rate_hz: float = 10.0
    confirm_frames: int = 3


def leg_extension_m(p_hip: ArrayLike, p_knee: ArrayLike, p_ankle: ArrayLike) -> float:
    """Signed distance of the ankle beyond the line through the knee perpendicular to the femur [m].

    Args:
        p_hip: (3,) hip joint [m].
        p_knee: (3,) knee joint [m].
        p_ankle: (3,) ankle joint [m].
    """
    hip = check_vector(p_hip, "p_hip", 3)
    knee = check_vector(p_knee, "p_knee", 3)
    ankle = check_vector(p_ankle, "p_ankle", 3)
    femur = knee - hip
    n = float(np.linalg.norm(femur))
    if n < 1e-6:
        raise PerceptionError("posture: hip and knee coincide, cannot compute the femur axis")
    return float(np.dot(ankle - knee, femur / n))


def is_leg_extended(p_hip: ArrayLike, p_knee: ArrayLike, p_ankle: ArrayLike,
                    config: PostureConfig | None = None) -> bool:
    """Seed 002, §II-C5: True when the ankle passes the femur's perpendicular by more than the threshold."""
    cfg = config or PostureConfig()
    return leg_extension_m(p_hip, p_knee, p_ankle) > cfg.extension_threshold_m


class PostureRecognizer:
    """Stateful recogniser: reports ``"extended"`` / ``"withdrawn"`` events when the posture changes.

    Args:
        config: threshold and rate.
    """

    def __init__(self, config: PostureConfig | None = None) -> None:
        self.config = config or PostureConfig()
        self.extended = False
        self._streak = 0

    def update(self, p_hip: ArrayLike | None, p_knee: ArrayLike | None, p_ankle: ArrayLike | None) -> str | None:
        """Feed one skeleton frame (None for untracked joints); returns ``"extended"``, ``"withdrawn"`` or None."""
        if p_hip is None or p_knee is None or p_ankle is None:
            return None
        now = is_leg_extended(p_hip, p_knee, p_ankle, self.config)
        if now == self.extended:
            self._streak = 0
            return None
        self._streak += 1
        if self._streak < self.config.confirm_frames:
            return None
        self._streak = 0
        self.extended = now
        return "extended" if now else "withdrawn"

    def reset(self) -> None:
        """Forget the last posture (the leg counts as withdrawn)."""
        self.extended = False
        self._streak = 0

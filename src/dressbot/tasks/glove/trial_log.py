"""The record of one glove trial: time series, events, the primitive sequence and peak forces."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass
class TrialLog:
    """Time series and events of one trial.

    ``force_*_n`` are the magnitudes of the true force each glove grasp applies to the glove (the
    simulator's, for figures and the peak forces; controllers read the wrench estimate).
    """

    t_s: list[float] = field(default_factory=list)
    force_left_n: list[float] = field(default_factory=list)
    force_right_n: list[float] = field(default_factory=list)
    visual_error_m: list[float] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    #: the primitives selected so far (kept when a safety stop ends the trial mid-primitive)
    sequence: list[dict[str, Any]] = field(default_factory=list)
    frames: list[tuple[str, Any]] = field(default_factory=list)
    peak_true_n: dict[str, float] = field(default_factory=lambda: {"left": 0.0, "right": 0.0})

    def sample(self, t_s: float, force_left_n: float, force_right_n: float, visual_error_m: float) -> None:
        """Append one control step's sample."""
        self.t_s.append(t_s)
        self.force_left_n.append(force_left_n)
        self.force_right_n.append(force_right_n)
        self.visual_error_m.append(visual_error_m)
        for a, f in (("left", force_left_n), ("right", force_right_n)):
            if f > self.peak_true_n[a]:
                self.peak_true_n[a] = f

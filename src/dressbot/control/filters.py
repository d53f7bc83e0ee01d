"""Signal filters for force estimates: the deadband of seed 000 and the median filter of seed 001.

Pure numpy, no simulator dependency (the simulator's sensor models use them too).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_positive

F64 = NDArray[np.float64]


def deadband(x: ArrayLike, threshold: float) -> F64:
    """Componentwise deadband: values with ``|x| <= threshold`` become 0, others shrink by ``threshold``.

    Seed 000 filters Baxter's noisy end-effector force estimate with a deadband before the force loops.
    The shrink keeps the output continuous at the threshold.
    """
    a = np.asarray(x, dtype=float)
    return np.sign(a) * np.maximum(np.abs(a) - threshold, 0.0)


class MedianFilter:
    """Running median over the last ``window`` samples of a vector signal (seed 001, §4.2).

    Args:
        window: number of samples (odd is customary; 1 is a pass-through).
    """

    def __init__(self, window: int) -> None:
        if window < 1:
            raise ValueError(f"window: expected >= 1, got {window}")
        self.window = window
        self._ring: F64 | None = None  # (window, dim) ring buffer, allocated at the first sample
        self._count = 0
        self._next = 0

    def reset(self) -> None:
        self._count = 0
        self._next = 0

    def update(self, x: ArrayLike) -> F64:
        """Add one sample and return the median of the buffered samples."""
        a = np.asarray(x, dtype=float)
        if self.window == 1:
            return a.copy()
        if self._ring is None or self._ring.shape[1:] != a.shape:
            self._ring = np.zeros((self.window, *a.shape))
            self._count = self._next = 0
        self._ring[self._next] = a
        self._next = (self._next + 1) % self.window
        self._count = min(self._count + 1, self.window)
        if self._count == 1:
            return a.copy()
        # np.median's value (the middle sample, or the mean of the two middle ones) from one sort: the
        # same numbers at a fraction of np.median's per-call overhead (this runs every control period)
        s = np.sort(self._ring[: self._count], axis=0)
        m = self._count // 2
        if self._count % 2:
            return s[m].copy()
        return (s[m - 1] + s[m]) / 2.0


class LowPass:
    """First-order low-pass filter with time constant ``tau_s`` [s], sampled every ``dt_s`` [s]."""

    def __init__(self, tau_s: float, dt_s: float) -> None:
        check_positive(dt_s, "dt_s")
        self.alpha = dt_s / (max(tau_s, 0.0) + dt_s)
        self._y: F64 | None = None

    def update(self, x: ArrayLike) -> F64:
        a = np.asarray(x, dtype=float)
        self._y = a.copy() if self._y is None else self._y + self.alpha * (a - self._y)
        return self._y.copy()

"""Signal filters for force estimates: the deadband of seed 000 and the median filter of seed 001.

Pure numpy, no simulator dependency (the simulator's sensor models use them too).
"""

from __future__ import annotations

from collections import deque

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
        self._buf: deque[F64] = deque(maxlen=window)

    def reset(self) -> None:
        self._buf.clear()

    def update(self, x: ArrayLike) -> F64:
        """Add one sample and return the median of the buffered samples."""
        self._buf.append(np.asarray(x, dtype=float).copy())
        if len(self._buf) == 1:
            return self._buf[0].copy()
        return np.median(np.stack(self._buf), axis=0)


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

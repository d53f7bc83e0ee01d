"""Force-based failure detection (seed 001, §4.2, Fig. 7).

The norm of the estimated end-effector force, median filtered (seed 001 §6: "after applying median
filter most of the noise was eliminated"), is compared with a threshold learned from the force profiles
of successful and failed trials. A trial's score is its peak filtered force norm over both arms; the
threshold maximises Youden's J = TPR - FPR on the training trials. The detection delay is the time from
the mechanical onset of the failure (the catch or the sticking) to the first filtered sample above the
threshold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]


def causal_median(x: ArrayLike, window: int) -> F64:
    """Running median over the last ``window`` samples of each column of ``x`` (n,) or (n, d).

    Equals a streaming median filter (``dressbot.control.filters.MedianFilter``): the first samples use
    the shorter history available.
    """
    a = np.asarray(x, dtype=float)
    if window < 1:
        raise InputError(f"window: expected >= 1, got {window}")
    one_d = a.ndim == 1
    A = a[:, None] if one_d else a
    n = A.shape[0]
    out = np.empty_like(A)
    head = min(window - 1, n)
    for i in range(head):
        out[i] = np.median(A[: i + 1], axis=0)
    if n >= window:
        win = np.lib.stride_tricks.sliding_window_view(A, window, axis=0)  # (n - w + 1, d, w)
        out[window - 1 :] = np.median(win, axis=-1)
    return out[:, 0] if one_d else out


class RocCurve(NamedTuple):
    """ROC of a score (higher = failure): false/true positive rates at decreasing thresholds."""

    thresholds: F64
    fpr: F64
    tpr: F64
    auc: float


def roc_curve(scores: ArrayLike, is_failure: ArrayLike) -> RocCurve:
    """ROC curve and area (trapezoidal; ties handled) of ``scores`` (n,) against labels (n,) bool."""
    s = check_array(scores, "scores", shape=(None,))
    y = np.asarray(is_failure, dtype=bool)
    if y.shape != s.shape:
        raise InputError(f"is_failure: expected {s.shape[0]} labels, got {y.shape}")
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    if n_pos == 0 or n_neg == 0:
        return RocCurve(np.array([np.inf]), np.array([0.0]), np.array([0.0]), float("nan"))
    thr = np.r_[np.inf, np.unique(s)[::-1]]
    tpr = np.array([np.sum(s[y] >= t) / n_pos for t in thr])
    fpr = np.array([np.sum(s[~y] >= t) / n_neg for t in thr])
    auc = float(np.sum(np.diff(fpr) * (tpr[1:] + tpr[:-1]) / 2.0))
    return RocCurve(thr, fpr, tpr, auc)


def youden_threshold(scores: ArrayLike, is_failure: ArrayLike) -> float:
    """Threshold maximising TPR - FPR; midway between the neighbouring scores for a margin."""
    roc = roc_curve(scores, is_failure)
    if not np.isfinite(roc.auc):
        raise InputError("is_failure: need both successful and failed trials to learn a threshold")
    j = roc.tpr - roc.fpr
    k = int(np.argmax(j))
    t = float(roc.thresholds[k])
    s = np.sort(np.asarray(scores, dtype=float))
    below = s[s < t]
    return 0.5 * (t + float(below[-1])) if below.size else t


@dataclass(frozen=True)
class ForceThresholdDetector:
    """Flags a failure when the median-filtered force norm of any arm exceeds ``threshold_n``.

    Attributes:
        threshold_n: force-norm threshold [N].
        median_window: median filter length [samples].
    """

    threshold_n: float
    median_window: int = 15

    def first_detection(self, t_s: ArrayLike, force_norm_n: ArrayLike, filtered: bool = False) -> float | None:
        """Time [s] of the first sample above the threshold in a force-norm trace (n,) or (n, arms)."""
        t = np.asarray(t_s, dtype=float)
        f = np.asarray(force_norm_n, dtype=float)
        ff = f if filtered else causal_median(f, self.median_window)
        over = np.asarray(ff > self.threshold_n)
        idx = np.flatnonzero(over.any(axis=1) if over.ndim == 2 else over)
        return float(t[idx[0]]) if idx.size else None

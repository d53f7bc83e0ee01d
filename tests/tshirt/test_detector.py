"""Force-based failure detection on synthetic profiles."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.tasks.tshirt.detector import ForceThresholdDetector, causal_median, roc_curve, youden_threshold


def test_causal_median_matches_streaming_filter():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 3))
    w = 5
    ref = np.array([np.median(x[max(0, i - w + 1) : i + 1], axis=0) for i in range(len(x))])
    np.testing.assert_allclose(causal_median(x, w), ref)
    np.testing.assert_allclose(causal_median(x[:, 0], w), ref[:, 0])


def test_median_filter_removes_spikes():
    x = np.ones(100)
    x[::10] = 50.0  # isolated spikes
    assert np.max(causal_median(x, 5)[5:]) == 1.0


def test_roc_separable_and_random():
    s = np.r_[np.linspace(1, 3, 20), np.linspace(5, 9, 10)]
    y = np.r_[np.zeros(20, bool), np.ones(10, bool)]
    assert roc_curve(s, y).auc == pytest.approx(1.0)
    thr = youden_threshold(s, y)
    assert 3.0 < thr < 5.0
    rng = np.random.default_rng(1)
    s = rng.normal(size=4000)
    y = rng.random(4000) < 0.5
    assert roc_curve(s, y).auc == pytest.approx(0.5, abs=0.03)


def test_detection_time_on_a_synthetic_profile():
    t = np.arange(0, 10, 0.01)
    rng = np.random.default_rng(2)
    force = 2.0 + rng.normal(0, 1.0, size=t.shape)
    force[t >= 4.0] += 5.0 * (t[t >= 4.0] - 4.0)  # the garment catches at 4 s and stretches
    det = ForceThresholdDetector(threshold_n=8.0, median_window=15)
    td = det.first_detection(t, force)
    assert td is not None and 4.9 < td < 5.6
    assert det.first_detection(t, np.full_like(t, 2.0)) is None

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


def _record(seed: int, success: bool, peak_n: float, outcome: dict[str, str], stopped: bool = False) -> dict:
    events = [[1.0, "safety_stop", "safety stop of arm 'left' (force_limit)"]] if stopped else []
    return {"seed": seed, "success": success, "peak_force_n": {"left": peak_n, "right": peak_n - 1.0},
            "events": events, "metrics": {"outcome": outcome, "failure_onset_s": None, "profile_dt_s": 0.02,
                                          "force_left_n": [peak_n], "force_right_n": [peak_n - 1.0]}}


def test_a_ring_that_never_reached_the_hand_counts_as_without_force_signature():
    """An ``approach`` failure (the ring never met the hand) carries only the garment's own pull, as a miss
    does; a stopped trial does not (the stop was a force). The AUC without them separates these records."""
    from dressbot.tasks.tshirt.experiments import detector_summary, no_force_signature

    ok = {"left": "success", "right": "success"}
    records = [_record(s, True, 8.0 + 0.1 * s, ok) for s in range(6)]
    records += [_record(10, False, 5.5, {"left": "approach", "right": "approach"}),
                _record(11, False, 5.6, {"left": "missed", "right": "approach"}),
                _record(12, False, 5.4, {"left": "missed", "right": "success"}),
                _record(13, False, 30.0, {"left": "dropped", "right": "success"}),
                _record(14, False, 45.0, {"left": "approach", "right": "approach"}, stopped=True)]
    assert [no_force_signature(r) for r in records[6:]] == [True, True, True, False, False]
    det = detector_summary(records)
    assert det["n_without_force_signature"] == 3
    assert det["auc_excluding_missed"] == pytest.approx(1.0)
    assert det["auc"] < 1.0

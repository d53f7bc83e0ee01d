"""The garment's per-trial friction range and the Fig. 6 trial's garment overrides (the sensitivity rows)."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.experiments.runner import TrialSpec
from dressbot.garments.tshirt import TShirtParams, sample_tshirt_params
from dressbot.tasks.tshirt import experiments


def test_friction_is_sampled_from_the_params_range_and_fixed_when_it_is_a_point() -> None:
    mus = [sample_tshirt_params(TShirtParams(), np.random.default_rng(s)).friction_coefficient for s in range(200)]
    assert 0.3 <= min(mus) < 0.32 and 0.58 < max(mus) <= 0.6
    # the default range draws what U(0.3, 0.6) drew before the range became a parameter (same trials)
    assert sample_tshirt_params(TShirtParams(), np.random.default_rng(7)).friction_coefficient == \
        np.random.default_rng(7).uniform(0.3, 0.6)
    fixed = TShirtParams(friction_min=0.6, friction_max=0.6)
    assert {sample_tshirt_params(fixed, np.random.default_rng(s)).friction_coefficient for s in range(5)} == {0.6}
    with pytest.raises(InputError, match="friction_max"):
        TShirtParams(friction_min=0.5, friction_max=0.4).validate()


class _Captured(Exception):
    pass


def test_trial_fn_applies_the_garment_overrides(monkeypatch: pytest.MonkeyPatch) -> None:
    seen = []

    def fake_run_trial(scenario, seed, backend):
        seen.append((scenario, seed, backend))
        raise _Captured

    monkeypatch.setattr(experiments, "run_trial", fake_run_trial)
    params = {"relative_deg": 10.0, "orientation": "demo", "robot": "kinematic"}
    for garment in ({}, {"rim_stretch_stiffness_n_per_m": 1000.0, "friction_min": 0.3, "friction_max": 0.3}):
        with pytest.raises(_Captured):
            experiments.trial_fn(TrialSpec(experiments.EXPERIMENT, "demo", 5, {**params, "garment_params": garment}))
    with pytest.raises(_Captured):
        experiments.trial_fn(TrialSpec(experiments.EXPERIMENT, "demo", 5, params))  # no "garment_params": the defaults
    (default, _, _), (changed, seed, backend), (plain, _, _) = seen
    assert default.garment == TShirtParams() == plain.garment and default == plain
    assert changed.garment == TShirtParams(rim_stretch_stiffness_n_per_m=1000.0, friction_max=0.3)
    assert changed.inclination_deg == default.inclination_deg == 10.0 and (seed, backend) == (5, "kinematic")


def _rec(success: bool, profile: list[float], seed: int = 0) -> dict:
    return {"success": success, "seed": seed, "peak_force_n": {"left": max(profile), "right": max(profile)},
            "metrics": {"profile_dt_s": 0.02, "force_left_n": profile, "force_right_n": [2 * f for f in profile]}}


def test_fig7_means_keep_the_trials_still_running_after_an_early_stop() -> None:
    # a failure stopped after 2 samples (a safety stop) no longer cuts every profile to its length
    recs = [_rec(True, [1.0, 1.0, 1.0, 1.0]), _rec(True, [3.0, 3.0, 3.0, 3.0]),
            _rec(False, [5.0, 45.0]), _rec(False, [5.0, 7.0, 29.0])]
    f7 = experiments.fig7_summary(recs)
    assert f7["t_s"] == [0.0, 0.02, 0.04, 0.06]
    assert f7["success_mean_left_n"] == [2.0, 2.0, 2.0, 2.0] and f7["success_mean_right_n"] == [4.0] * 4
    assert f7["failure_mean_left_n"] == [5.0, 26.0, 29.0]  # the stopped trial leaves the mean when it ends
    assert f7["running_failure"] == [2, 2, 1] and f7["running_success"] == [4 // 2] * 4
    assert (f7["mean_peak_success_n"], f7["mean_peak_failure_n"]) == (2.0, 37.0)

"""Studies as distributions: seeds of development and held-out studies, per-study values, intervals."""

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.jacket.bench import HELD_OUT_STUDY_SEED, study_seeds, trial_seed, user_name
from dressbot.tasks.jacket.studies import study_summary


def test_study_seeds_keep_development_below_the_held_out_range():
    assert study_seeds(0, 3, False) == [0, 1, 2]
    assert study_seeds(0, 3, True) == [HELD_OUT_STUDY_SEED, HELD_OUT_STUDY_SEED + 1, HELD_OUT_STUDY_SEED + 2]
    with pytest.raises(InputError, match="held-out"):
        study_seeds(995, 10, False)
    with pytest.raises(InputError, match="studies"):
        study_seeds(0, 0, False)
    # trial seeds and user names of different studies never collide
    seeds = {trial_seed(s, i, r) for s in (0, 1, 1000) for i in range(5) for r in range(3)}
    assert len(seeds) == 3 * 5 * 3
    assert user_name(0.5, 3) != user_name(0.5, 4) != user_name(0.5, 4, oracle=True)


def _rec(study, mode, success, effort):
    return {"params": {"study": study}, "method": mode, "success": success, "metrics": {"effort": effort}}


def test_study_summary_gives_per_study_rates_and_paired_effects():
    recs = []
    for s in range(4):
        recs += [_rec(s, "naive", True, 0.4), _rec(s, "naive", s % 2 == 0, 0.5)]
        recs += [_rec(s, "personalised", True, 0.3), _rec(s, "personalised", True, 0.3 + 0.01 * s)]
    out = study_summary(recs)
    assert out["studies"] == 4
    assert out["by_mode"]["naive"]["success_rate"]["median"] == pytest.approx(0.75)
    assert out["by_mode"]["personalised"]["success_rate"]["ci95"] == pytest.approx([1.0, 1.0])
    eff = out["effects"]["personalised - naive"]
    assert eff["success_rate"]["median"] == pytest.approx(0.25)  # per study 0 / 0.5 / 0 / 0.5
    per_study_effort = [np.median([0.3, 0.3 + 0.01 * s]) - 0.45 for s in range(4)]
    assert eff["effort"]["median"] == pytest.approx(np.median(per_study_effort))

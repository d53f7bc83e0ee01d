"""``run_studies``: batches of study seeds, dev and held-out apart, resume (the trials are stubbed)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from test_study_summary import _records

from dressbot.tasks.shoe import study
from dressbot.tasks.shoe.participants import make_participants


def _fake_run_seeds(calls: list[list[int]]):  # type: ignore[no-untyped-def]
    def run(out: Path, prof: Any, seeds: list[int], shoes: Any, n_workers: Any, progress: bool) -> dict[int, Any]:
        calls.append(list(seeds))
        res = {}
        for sd in seeds:
            recs = _records()
            for r in recs:  # study seed s: group 1's pointing trials take s seconds longer
                if r["metrics"]["group"] == 1 and r["metrics"]["modality"] == "pointing":
                    r["time_s"] += sd % 100
            res[sd] = (recs, make_participants(sd, 4), {})
        return res
    return run


def test_run_studies_batches_dev_and_held_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[list[int]] = []
    monkeypatch.setattr(study, "_run_seeds", _fake_run_seeds(calls))
    monkeypatch.setattr(study, "locate_shoes", lambda: ({}, "config"))
    res = study.run_studies(tmp_path, 3, profile="tiny", seed=10, held_out=2)
    assert res["dev_seeds"] == [10, 11, 12] and res["held_out_seeds"] == [1000, 1001]
    assert sorted(s for c in calls for s in c) == [10, 11, 12, 1000, 1001]
    assert all(len(c) <= study.STUDIES_PER_BATCH for c in calls)
    # group 1 pointing, completed trials: (100 + 101) / 2 + seed offset -> median over dev seeds 10, 11, 12
    d = res["dev"]["time_completed_s_1_pointing"]
    assert d["n"] == 3 and d["median"] == pytest.approx(100.5 + 11)
    assert res["held_out"]["time_completed_s_1_pointing"]["median"] == pytest.approx(100.5 + 0.5)
    lines = [json.loads(x) for x in (tmp_path / "studies.jsonl").read_text().splitlines()]
    assert {x["seed"]: x["held_out"] for x in lines} == {10: False, 11: False, 12: False, 1000: True, 1001: True}
    assert "| task success |" in (tmp_path / "distribution.md").read_text()
    # resume: nothing is run again
    calls.clear()
    again = study.run_studies(tmp_path, 3, profile="tiny", seed=10, held_out=2)
    assert calls == [] and again["dev"] == res["dev"]


def test_a_participants_trials_run_in_order_one_round_at_a_time(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A group-2 trial loads what the participant's earlier trials saved: no two trials of one participant and
    calibration may run at once, and they run in the participant's order; cell 2e adjusts its own store."""
    calls: list[list[Any]] = []

    def fake_run_trials(fn: Any, specs: list[Any], **kw: Any) -> list[dict[str, Any]]:
        calls.append(list(specs))
        if fn is study._prepare:
            return [{"params": s.params, "metrics": {"bank": {}}} for s in specs]
        return [{"trial_id": s.trial_id, "params": s.params} for s in specs]

    monkeypatch.setattr(study, "run_trials", fake_run_trials)
    prof = study.StudyProfile(participants=4, trials=2, renditions=1, robot="kinematic")
    recs, people, _ = study._run_seeds(tmp_path, prof, [3], {}, 1, False)[3]
    rounds = calls[1:]
    assert len(rounds) == 4  # 2 modalities x 2 trials
    for specs in rounds:
        cells = [(s.params["participant"]["pid"], s.params["calibration"]) for s in specs]
        assert len(cells) == len(set(cells))
    for p in people:
        seen = [(s.method, s.params["trial"]) for specs in rounds for s in specs
                if s.params["participant"]["pid"] == p.pid and s.params["calibration"] == "paper"]
        assert seen == [(m, k) for m in p.order for k in range(2)]
    stores = {s.params["calibration"]: s.params["store"] for specs in rounds for s in specs}
    assert set(stores) == {"paper", "elevation"} and stores["paper"] != stores["elevation"]
    assert Path(stores["elevation"]).exists()
    # the records come back participant by participant, as before the rounds
    pids = [r["params"]["participant"]["pid"] for r in recs]
    assert pids == sorted(pids, key=[p.pid for p in people].index)


def test_every_batch_copies_its_calibrated_profiles_for_cell_2e(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """`run_studies` runs batches of study seeds into one directory, so the trial stream already exists
    when the second batch starts: its cell 2e must still get a copy of the profiles its preparation
    calibrated (before, only the first batch did; later ones ran 2e on an empty store, uncalibrated)."""
    from dressbot.tasks.shoe.personalization import Calibration, ShoeProfile, load_profile, save_profile
    from dressbot.usermodel.store import ProfileStore

    elevation_stores: dict[int, set[str]] = {}

    def fake_run_trials(fn: Any, specs: list[Any], **kw: Any) -> list[dict[str, Any]]:
        if fn is study._prepare:  # "calibrate" every participant into its study's store
            for s in specs:
                name = study.Participant.from_dict(s.params["participant"]).name
                save_profile(ProfileStore(s.params["store"]), name, ShoeProfile().with_calibration(Calibration(0.5)))
            return [{"params": s.params, "metrics": {"bank": {}}} for s in specs]
        for s in specs:
            if s.params["calibration"] == "elevation":
                elevation_stores.setdefault(s.params["study_seed"], set()).add(s.params["store"])
        (tmp_path / "trials.jsonl").write_text("{}\n")  # the shared stream exists after the first round
        return [{"trial_id": s.trial_id, "params": s.params} for s in specs]

    monkeypatch.setattr(study, "run_trials", fake_run_trials)
    prof = study.StudyProfile(participants=2, trials=1, renditions=1, robot="kinematic")
    for batch in ([3, 4], [5, 6]):
        study._run_seeds(tmp_path, prof, batch, {}, 1, False)
    assert set(elevation_stores) == {3, 4, 5, 6}
    for sd, paths in elevation_stores.items():
        (path,) = paths
        names = [p.name for p in make_participants(sd, 2) if p.group == 2]
        assert names and all(load_profile(ProfileStore(path), n)[0].calibration.a == 0.5 for n in names), sd

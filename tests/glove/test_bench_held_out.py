"""``dressbot glove bench`` runs the held-out seeds beside the development seeds (issue 12 item 7)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.glove.experiments import (
    HELD_OUT_SEED,
    PROFILES,
    held_out_seed,
    markdown,
    seed_range,
    specs,
    summarise,
    table1_markdown,
)
from dressbot.tasks.glove.trial import METHODS


def test_quick_profile_runs_the_same_trials_on_the_held_out_seeds():
    plan = PROFILES["quick"]
    assert plan.held_out_seed == HELD_OUT_SEED == 1000
    out = specs(plan)
    dev = [s for s in out if not s.experiment.startswith("glove.heldout.")]
    held = [s for s in out if s.experiment.startswith("glove.heldout.")]
    assert len(dev) == len(held) == 3 * 10 + 4 * 3 + 2 * 10
    # the same scenarios and methods, shifted seeds; the development trials keep their names and ids
    assert [(s.experiment, s.method, s.seed + 1000, s.params) for s in dev] == \
        [(s.experiment.replace("heldout.", ""), s.method, s.seed, s.params) for s in held]
    assert {s.seed for s in dev if s.experiment == "glove.table1"} == set(range(10))
    assert {s.seed for s in held if s.experiment == "glove.heldout.table1"} == set(range(1000, 1010))
    assert specs(PROFILES["tiny"]) == [s for s in specs(replace(PROFILES["tiny"], held_out_seed=2000))
                                       if not s.experiment.startswith("glove.heldout.")]


def test_only_the_smoke_profile_caps_fig4s_primitive_budget_and_the_garment_keeps_it():
    from dressbot.tasks.glove.trial import _config_from_params

    tiny = [s for s in specs(PROFILES["tiny"]) if s.experiment == "glove.fig4"]
    assert [s.params["n"] for s in tiny] == [1, 4]
    assert all(_config_from_params(s.params).max_primitives == 6 for s in tiny)
    flex = [s for s in specs(replace(PROFILES["tiny"], garment="flex")) if s.experiment == "glove.fig4"]
    assert all(s.params["config"] == {"max_primitives": 6, "garment": "flex"} for s in flex)
    # quick and full run Fig. 4 with the task's own budget (the records of the main job are unchanged)
    for name in ("quick", "full"):
        assert all("config" not in s.params for s in specs(PROFILES[name]))


def test_held_out_seeds_may_not_overlap_the_development_seeds():
    with pytest.raises(InputError, match="overlap"):
        specs(replace(PROFILES["full"], seed=980))  # dev 980-1019 (Fig. 5: 40) meets held-out 1000
    specs(replace(PROFILES["full"], seed=960))  # 960-999: fine


def test_seed_arguments():
    assert seed_range("1000-1002") == [1000, 1001, 1002] and seed_range("7") == [7]
    assert held_out_seed("1000") == 1000
    for bad in ("a-b", "5-3", "-1"):
        with pytest.raises(InputError):
            seed_range(bad)
    with pytest.raises(InputError, match="first held-out seed"):
        held_out_seed("1000-1029")


def _rec(experiment: str, method: str, seed: int, success: bool, terminated: str = "", contact: float = 0.0):
    return {"experiment": experiment, "method": method, "seed": seed, "params": {"robot": "sim"},
            "success": success, "peak_force_n": {"left": 1.0},
            "metrics": {"terminated": terminated, "peak_robot_hand_contact_n": contact,
                        "perception_fallbacks": {"kept": 1}, "oracle_reads": {}}}


def test_summary_and_tables_put_held_out_beside_dev():
    recs = []
    for m in METHODS:
        recs += [_rec("glove.table1", m, 0, True, contact=3.0), _rec("glove.table1", m, 1, False, "budget", 16.0)]
        recs += [_rec("glove.heldout.table1", m, s, False, "no valid action", 6.0) for s in (1000, 1001, 1002)]
    s = summarise(recs)
    assert s["table1"]["ours"]["successes"] == 1 and s["table1"]["ours"]["trials"] == 2
    assert s["table1"]["ours"]["seeds"] == "0-1"
    assert s["table1"]["ours"]["robot_hand_contact"] == {"max_n": 16.0, "median_n": 9.5, "over_5n": 1,
                                                         "over_15n": 1}
    h = s["held_out"]["table1"]["ours"]
    assert (h["successes"], h["trials"], h["seeds"]) == (0, 3, "1000-1002")
    assert h["failure_terminations"] == {"no valid action": 3}
    assert s["perception_fallbacks"] == {"kept": 6} and s["held_out"]["perception_fallbacks"] == {"kept": 9}
    t = table1_markdown(s)
    assert "| ours | 23/30 | 1/2 (1 budget) | 0/3 (3 no valid action) |" in t
    assert "dev seeds 0-1" in t and "held-out seeds 1000-1002" in t
    assert "held-out 0/3 (seeds 1000-1002)" in markdown(s)
    assert "held_out" not in summarise([r for r in recs if r["experiment"] == "glove.table1"])


@pytest.mark.parametrize(("argv", "seed", "held"), [
    (["--profile", "quick"], 0, 1000),
    (["--profile", "full", "--seed", "5", "--held-out", "2000"], 5, 2000),
    (["--profile", "quick", "--held-out", "none"], 0, None),
    (["--profile", "tiny"], 0, None),
    (["--profile", "quick", "--trials", "6"], 0, 1000),
])
def test_cli_passes_the_held_out_seed_to_the_bench(monkeypatch, tmp_path, argv, seed, held):
    import argparse

    import dressbot.tasks.glove.experiments as ex
    from dressbot.tasks.glove.cli import register

    seen = {}

    def fake_run_bench(plan, out_dir, **kw):
        seen["plan"] = plan
        (out_dir / "comparison.md").parent.mkdir(parents=True, exist_ok=True)
        (out_dir / "comparison.md").write_text("x", encoding="utf-8")
        return {}, [], []

    monkeypatch.setattr(ex, "run_bench", fake_run_bench)
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="cmd").add_parser("glove"))
    args = parser.parse_args(["glove", "bench", *argv, "--out", str(tmp_path)])
    assert args.func(args) == 0
    plan = seen["plan"]
    assert (plan.seed, plan.held_out_seed) == (seed, held)
    if "--trials" in argv:
        assert (plan.table1_trials, plan.fig4_trials, plan.fig5_trials) == (6, 2, 8)

"""``dressbot reproduce --profile full``'s flex subset: pairing flex and reduced-order records of the same
trials, the rows it adds, and that only the full profile of a real section runs it."""

from __future__ import annotations

from pathlib import Path

import dressbot.experiments.flex_subset as fs
from dressbot.experiments.report_types import ComparisonRow, ReportSection
from dressbot.experiments.reproduce import run_section


def _rec(seed: int, success: bool, flex: bool, diverged: bool = False) -> dict:
    params = {"relative_deg": 0.0, "orientation": "demo", "robot": "sim", **({"garment": "flex"} if flex else {})}
    outcome = {"left": "diverged" if diverged else ("success" if success else "missed"), "right": "success"}
    return {"experiment": "tshirt.fig6", "method": "demo", "seed": seed, "params": params, "success": success,
            "metrics": {"relative_deg": 0.0, "outcome": outcome}}


def test_flex_records_pair_with_the_reduced_order_records_of_the_same_trial() -> None:
    flex = [_rec(1, True, True), _rec(2, False, True, diverged=True), _rec(3, False, True)]
    reduced = [_rec(2, True, False), _rec(1, True, False), _rec(4, True, False)]  # seed 3 not run reduced-order
    pairs = fs.flex_pairs(flex, reduced)
    assert [(f["seed"], r["seed"]) for f, r in pairs] == [(1, 1), (2, 2)]
    row = fs.flex_row("Fig. 6 at +0 deg", pairs)
    assert row.ours == "1/2 (2/2)" and row.ours_value == 0.5
    assert row.note == "outcome agreement 1/2; diverged 1"


def test_add_flex_subset_appends_rows_beside_the_section(monkeypatch, tmp_path: Path) -> None:
    row = ComparisonRow("Fig. 6 at +0 deg: success, flex cloth (reduced-order, same trials)", "-", "1/1 (1/1)", 1.0)
    monkeypatch.setitem(fs.SUBSETS, "tshirt", lambda d, p: ([row], ["flex note"], {"tshirt_fig6": {"+0": "1/1"}}))
    base = ReportSection("tshirt", "T", {"fig6": {}}, rows=[ComparisonRow("q", "1", "1")], discussion=["d"])
    out = fs.add_flex_subset(base, tmp_path, False)
    assert [r.quantity for r in out.rows] == ["q", row.quantity] and out.discussion == ["d", "flex note"]
    assert out.summary["flex_subset"] == {"tshirt_fig6": {"+0": "1/1"}} and "fig6" in out.summary
    shoe = ReportSection("shoe", "S", {})
    assert fs.add_flex_subset(shoe, tmp_path, False) is shoe  # no flex subset for the shoe


def test_only_the_full_profile_of_a_real_section_runs_the_flex_subset(monkeypatch, tmp_path: Path) -> None:
    import _fake_section_ok as fake_module

    monkeypatch.setitem(fake_module.N_TRIALS, "full", 12)  # the stand-in's trials, few at every profile
    monkeypatch.setitem(fake_module.N_TRIALS, "quick", 12)
    calls = []
    monkeypatch.setitem(fs.SUBSETS, "glove", lambda d, p: calls.append(d) or ([], [], {}))
    fake = "_fake_section_ok"
    for profile in ("tiny", "full"):  # a stand-in section module: never
        assert run_section("glove", fake, profile, tmp_path, False).status == "ok"
    assert calls == []
    # the system's own section module (here the stand-in registered as the glove's): the full profile only
    import dressbot.experiments.reproduce as rp

    monkeypatch.setitem(rp.SECTION_MODULES, "glove", fake)
    for profile in ("tiny", "quick", "full"):
        assert run_section("glove", fake, profile, tmp_path / profile, False).status == "ok"
    assert calls == [tmp_path / "full" / "glove"]


def _as_records(specs: list) -> list[dict]:
    return [{"experiment": s.experiment, "method": s.method, "seed": s.seed, "params": s.params, "success": True,
             "metrics": {}} for s in specs]


def test_the_task_subsets_pair_with_the_trials_their_sections_run() -> None:
    from dataclasses import replace

    from dressbot.tasks.glove.experiments import PROFILES as GLOVE
    from dressbot.tasks.glove.experiments import BenchPlan, specs
    from dressbot.tasks.glove.flex_subset import TABLE1_TRIALS  # noqa: F401
    from dressbot.tasks.tshirt.experiments import PROFILES as TSHIRT
    from dressbot.tasks.tshirt.experiments import sweep_specs
    from dressbot.tasks.tshirt.flex_subset import ANGLES_DEG  # noqa: F401

    # the glove: the full profile's Table I trials (seeds 0-29) include the subset's 10 per method
    flex = _as_records(specs(BenchPlan(TABLE1_TRIALS, 0, 0, garment="flex")))
    assert len(fs.flex_pairs(flex, _as_records(specs(GLOVE["full"])))) == len(flex) == 3 * TABLE1_TRIALS
    # the T-shirt: the full sweep's trials at the subset's angles (the same seeds per angle)
    cfg = TSHIRT["full"]["sweep"]
    flex = _as_records(sweep_specs(list(ANGLES_DEG), replace(cfg, garment="flex")))
    section = _as_records(sweep_specs([float(a) for a in range(-60, 61, 5)], cfg))
    assert len(fs.flex_pairs(flex, section)) == len(flex) == len(ANGLES_DEG) * cfg.trials_per_angle

"""The flex-cloth subset of ``dressbot reproduce --profile full`` (issue 13, item 4).

After a system's section is built at the full profile, :func:`add_flex_subset` runs a subset of its trials
again with the garment as MuJoCo flex cloth (``--garment flex``, docs/cloth.md) and adds rows beside the
reduced-order results of the same trials (the same specs and seeds, read back from the section's own trial
stream: they are not run twice) plus a discussion line:

* glove (seed 000): :data:`GLOVE_TABLE1_TRIALS` Table I trials per method (seeds 0-9) with the flex glove;
* T-shirt (seed 001): the Fig. 6 sweep at :data:`TSHIRT_ANGLES_DEG` with the flex sleeves, the full
  profile's trials per angle, on the development and the held-out seeds.

Rows give the flex and the reduced-order success counts of the same trials, their agreement, and the
``diverged`` endings. Only the full profile runs it (the quick and tiny profiles' cost is unchanged).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from dressbot.experiments.report_types import ComparisonRow, ReportSection
from dressbot.experiments.runner import run_trials

#: Table I trials per method with the flex glove (seeds 0..9 of the full profile's 30)
GLOVE_TABLE1_TRIALS = 10
#: Fig. 6 inclinations relative to the demonstrated posture [deg] with the flex T-shirt
TSHIRT_ANGLES_DEG = (-30.0, -15.0, 0.0, 15.0, 30.0)


def _pairs(flex: list[dict[str, Any]], reduced: list[dict[str, Any]]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """Flex and reduced-order records of the same trial (experiment, method, seed, params less the garment)."""
    def key(r: dict[str, Any]) -> tuple[Any, ...]:
        p = {k: v for k, v in r.get("params", {}).items() if k not in ("config", "garment")}
        return r["experiment"], r["method"], int(r["seed"]), tuple(sorted((k, str(v)) for k, v in p.items()))

    red = {key(r): r for r in reduced}
    return [(f, red[key(f)]) for f in flex if key(f) in red]


def _diverged(r: dict[str, Any]) -> bool:
    """A trial that ended as ``diverged`` (glove: ``terminated``; T-shirt: an arm's outcome)."""
    m = r.get("metrics", {})
    outcome = m.get("outcome")
    return (m.get("terminated") == "diverged" or bool(m.get("flex", {}).get("diverged"))
            or (isinstance(outcome, dict) and "diverged" in outcome.values()))


def _rows(label: str, pairs: list[tuple[dict[str, Any], dict[str, Any]]]) -> ComparisonRow:
    n = len(pairs)
    k_flex = sum(bool(f["success"]) for f, _ in pairs)
    k_red = sum(bool(r["success"]) for _, r in pairs)
    agree = sum(bool(f["success"]) == bool(r["success"]) for f, r in pairs)
    div = sum(_diverged(f) for f, _ in pairs)
    return ComparisonRow(f"{label}: success, flex cloth (reduced-order, same trials)", "-",
                         f"{k_flex}/{n} ({k_red}/{n})", k_flex / n if n else None,
                         f"outcome agreement {agree}/{n}; diverged {div}")


def glove_subset(section_dir: Path, progress: bool) -> tuple[list[ComparisonRow], list[str], dict[str, Any]]:
    """Table I with the flex glove beside the reduced-order glove on the same seeds."""
    from dressbot.tasks.glove.experiments import BenchPlan, specs
    from dressbot.tasks.glove.trial import METHODS, trial_fn

    plan = BenchPlan(GLOVE_TABLE1_TRIALS, 0, 0, garment="flex")
    flex = run_trials(trial_fn, specs(plan), stream_path=section_dir / "trials_flex.jsonl", n_workers=2,
                      desc="glove flex", progress=progress)
    reduced = run_trials(trial_fn, specs(BenchPlan(GLOVE_TABLE1_TRIALS, 0, 0)),
                         stream_path=section_dir / "trials.jsonl", n_workers=2, desc="glove reduced",
                         progress=progress)
    pairs = _pairs(flex, reduced)
    rows = [_rows(f"Table I {m} (seeds 0-{GLOVE_TABLE1_TRIALS - 1})", [p for p in pairs if p[0]["method"] == m])
            for m in METHODS]
    rtf = [r["metrics"]["flex"]["cloth_real_time_factor"] for r in flex if "flex" in r.get("metrics", {})]
    note = (f"Flex subset: {GLOVE_TABLE1_TRIALS} Table I trials per method with the glove as MuJoCo flex cloth "
            "(garments.flex.glove, docs/cloth.md), beside the reduced-order glove on the same seeds"
            + (f"; the cloth stepped at a median {sorted(rtf)[len(rtf) // 2]:.2f}x real time." if rtf else "."))
    return rows, [note], {"glove_table1": {r.quantity: r.ours for r in rows}}


def tshirt_subset(section_dir: Path, progress: bool) -> tuple[list[ComparisonRow], list[str], dict[str, Any]]:
    """The Fig. 6 sweep at five angles with the flex T-shirt beside the reduced-order shirt (dev, held-out)."""
    from dataclasses import replace

    from dressbot.tasks.tshirt.experiments import DEV_SEED, HELD_OUT_SEED, PROFILES, sweep_specs, trial_fn

    base = PROFILES["full"]["sweep"]
    rows: list[ComparisonRow] = []
    out: dict[str, Any] = {}
    rtf: list[float] = []
    for split, seed, tag in (("development", DEV_SEED, ""), ("held-out", HELD_OUT_SEED, "_heldout")):
        cfg = replace(base, seed=seed)
        flex = run_trials(trial_fn, sweep_specs(list(TSHIRT_ANGLES_DEG), replace(cfg, garment="flex")),
                          stream_path=section_dir / f"trials_demo{tag}_flex.jsonl", n_workers=cfg.n_workers,
                          desc=f"tshirt flex {split}", progress=progress)
        reduced = run_trials(trial_fn, sweep_specs(list(TSHIRT_ANGLES_DEG), cfg),
                             stream_path=section_dir / f"trials_demo{tag}.jsonl", n_workers=cfg.n_workers,
                             desc=f"tshirt reduced {split}", progress=progress)
        pairs = _pairs(flex, reduced)
        rtf += [r["metrics"]["flex"]["cloth_real_time_factor"] for r in flex if "flex" in r.get("metrics", {})]
        for a in TSHIRT_ANGLES_DEG:
            row = _rows(f"Fig. 6 at {a:+g} deg, {split} seeds",
                        [p for p in pairs if float(p[0]["metrics"]["relative_deg"]) == a])
            rows.append(row)
            out[f"{split} {a:+g}"] = row.ours
    note = ("Flex subset: the Fig. 6 sweep at " + ", ".join(f"{a:+g}" for a in TSHIRT_ANGLES_DEG)
            + " deg with the T-shirt's sleeves as MuJoCo flex cloth (garments.flex.shirt, docs/cloth.md; the shirt "
            "body between the grippers stays the reduced-order tension element), beside the reduced-order shirt on "
            "the same trials" + (f"; the cloth stepped at a median {sorted(rtf)[len(rtf) // 2]:.2f}x real time."
                                 if rtf else "."))
    return rows, [note], {"tshirt_fig6": out}


#: system key -> its flex subset
SUBSETS: dict[str, Callable[[Path, bool], tuple[list[ComparisonRow], list[str], dict[str, Any]]]] = {
    "glove": glove_subset, "tshirt": tshirt_subset}


def add_flex_subset(section: ReportSection, section_dir: Path, progress: bool) -> ReportSection:
    """Run the section's flex subset (if it has one) and add its rows, discussion and summary."""
    fn = SUBSETS.get(section.key)
    if fn is None:
        return section
    rows, notes, summary = fn(Path(section_dir), progress)
    section.rows = [*section.rows, *rows]
    section.discussion = [*section.discussion, *notes]
    section.summary = {**section.summary, "flex_subset": summary}
    return section


__all__ = ["GLOVE_TABLE1_TRIALS", "SUBSETS", "TSHIRT_ANGLES_DEG", "add_flex_subset", "glove_subset",
           "tshirt_subset"]

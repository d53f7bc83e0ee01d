"""The glove's flex subset of ``dressbot reproduce --profile full`` (``experiments.flex_subset``): Table I
with the glove as MuJoCo flex cloth beside the reduced-order glove on the same seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dressbot.experiments.flex_subset import flex_pairs, flex_row
from dressbot.experiments.report_types import ComparisonRow
from dressbot.experiments.runner import run_trials
from dressbot.tasks.glove.experiments import BenchPlan, specs
from dressbot.tasks.glove.trial import METHODS, trial_fn

#: Table I trials per method with the flex glove (seeds 0..9 of the full profile's 30)
TABLE1_TRIALS = 10


def flex_subset(section_dir: Path, progress: bool) -> tuple[list[ComparisonRow], list[str], dict[str, Any]]:
    """Rows (one per method), a discussion line and the summary of :data:`TABLE1_TRIALS` Table I trials per
    method with the flex glove (stream ``trials_flex.jsonl``), beside the same trials with the reduced-order
    glove (read back from the section's ``trials.jsonl``)."""
    flex = run_trials(trial_fn, specs(BenchPlan(TABLE1_TRIALS, 0, 0, garment="flex")),
                      stream_path=Path(section_dir) / "trials_flex.jsonl", n_workers=2, desc="glove flex",
                      progress=progress)
    reduced = run_trials(trial_fn, specs(BenchPlan(TABLE1_TRIALS, 0, 0)),
                         stream_path=Path(section_dir) / "trials.jsonl", n_workers=2, desc="glove reduced-order",
                         progress=progress)
    pairs = flex_pairs(flex, reduced)
    rows = [flex_row(f"Table I {m} (seeds 0-{TABLE1_TRIALS - 1})", [p for p in pairs if p[0]["method"] == m])
            for m in METHODS]
    rtf = sorted(r["metrics"]["flex"]["cloth_real_time_factor"] for r in flex if "flex" in r.get("metrics", {}))
    note = (f"Flex subset: {TABLE1_TRIALS} Table I trials per method with the glove as MuJoCo flex cloth "
            "(garments.flex.glove, docs/cloth.md), beside the reduced-order glove on the same seeds"
            + (f"; the cloth stepped at a median {rtf[len(rtf) // 2]:.2f}x real time (wall)." if rtf else "."))
    return rows, [note], {"glove_table1": {r.quantity: r.ours for r in rows}}

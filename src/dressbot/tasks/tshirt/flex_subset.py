"""The T-shirt's flex subset of ``dressbot reproduce --profile full`` (``experiments.flex_subset``): the
Fig. 6 sweep at five angles with the sleeves as MuJoCo flex cloth beside the reduced-order shirt, on the
development and the held-out seeds."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from dressbot.experiments.flex_subset import flex_pairs, flex_row
from dressbot.experiments.report_types import ComparisonRow
from dressbot.experiments.runner import run_trials
from dressbot.tasks.tshirt.experiments import DEV_SEED, HELD_OUT_SEED, PROFILES, sweep_specs, trial_fn

#: Fig. 6 inclinations relative to the demonstrated posture [deg] with the flex T-shirt
ANGLES_DEG = (-30.0, -15.0, 0.0, 15.0, 30.0)


def flex_subset(section_dir: Path, progress: bool) -> tuple[list[ComparisonRow], list[str], dict[str, Any]]:
    """Rows (one per angle and seed split), a discussion line and the summary of the full profile's Fig. 6
    trials at :data:`ANGLES_DEG` with the flex T-shirt (streams ``trials_demo[_heldout]_flex.jsonl``), beside
    the same trials with the reduced-order shirt (the sweep's own streams; angles the sweep did not reach
    are run)."""
    base = PROFILES["full"]["sweep"]
    rows: list[ComparisonRow] = []
    out: dict[str, Any] = {}
    rtf: list[float] = []
    for split, seed, tag in (("development", DEV_SEED, ""), ("held-out", HELD_OUT_SEED, "_heldout")):
        cfg = replace(base, seed=seed)
        flex = run_trials(trial_fn, sweep_specs(list(ANGLES_DEG), replace(cfg, garment="flex")),
                          stream_path=Path(section_dir) / f"trials_demo{tag}_flex.jsonl", n_workers=cfg.n_workers,
                          desc=f"tshirt flex {split}", progress=progress)
        reduced = run_trials(trial_fn, sweep_specs(list(ANGLES_DEG), cfg),
                             stream_path=Path(section_dir) / f"trials_demo{tag}.jsonl", n_workers=cfg.n_workers,
                             desc=f"tshirt reduced-order {split}", progress=progress)
        pairs = flex_pairs(flex, reduced)
        rtf += [r["metrics"]["flex"]["cloth_real_time_factor"] for r in flex if "flex" in r.get("metrics", {})]
        for a in ANGLES_DEG:
            row = flex_row(f"Fig. 6 at {a:+g} deg, {split} seeds",
                           [p for p in pairs if float(p[0]["metrics"]["relative_deg"]) == a])
            rows.append(row)
            out[f"{split} {a:+g}"] = row.ours
    rtf.sort()
    note = ("Flex subset: the Fig. 6 sweep at " + ", ".join(f"{a:+g}" for a in ANGLES_DEG)
            + " deg with the T-shirt's sleeves as MuJoCo flex cloth (garments.flex.shirt, docs/cloth.md; the shirt "
            "body between the grippers stays the reduced-order tension element), beside the reduced-order shirt on "
            "the same trials" + (f"; the cloth stepped at a median {rtf[len(rtf) // 2]:.2f}x real time (wall)."
                                 if rtf else "."))
    return rows, [note], {"tshirt_fig6": out}

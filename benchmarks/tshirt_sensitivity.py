"""Sensitivity of seed 001's Fig. 6 to the T-shirt's compliance and friction parameters (issue 12).

    PYTHONPATH=src .venv/bin/python benchmarks/tshirt_sensitivity.py [--robot sim|kinematic] [--trials 3]
        [--angles -20 -15 -10 0 5] [--rows default k_rim_250 ...] [--out out/tshirt_sensitivity] [--workers 1]

One parameter of :class:`dressbot.garments.tshirt.TShirtParams` (or of the teacher,
:class:`dressbot.tasks.tshirt.teach.TeachParams`) is changed at a time (rows :data:`ROWS`); each row
runs the Fig. 6 trials of :mod:`dressbot.tasks.tshirt.experiments` (its ``trial_fn``, its trial seeds: trial ``j``
at angle ``a`` has the seed the bench gives it, so the default row repeats the bench's first ``--trials`` trials
per angle) at every angle of ``--angles``, on the development seeds (master seed 1) and the held-out seeds
(master seed 1000) side by side; the teaching is re-run with the changed garment (as a real change of shirt
would). Writes ``sensitivity.json`` and ``sensitivity.md`` (success per angle, failure-free range, arm outcomes,
safety stops) under ``--out``; trials stream to JSONL there, so an interrupted run resumes.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from dressbot.core.io import write_json
from dressbot.experiments.runner import TrialSpec, keep_pools, run_trials
from dressbot.tasks.tshirt.experiments import (
    DEV_SEED,
    HELD_OUT_SEED,
    SweepConfig,
    _specs,
    fig6_summary,
    fig7_summary,
    trial_fn,
)

#: row name -> (TShirtParams overrides, TeachParams overrides, what the row means). The defaults are in
#: docs/tshirt.md's parameter table.
ROWS: dict[str, tuple[dict[str, float], dict[str, float], str]] = {
    "default": ({}, {}, "default (k_rim 500 N/m, entry compliance 1 cm, k_lat 150 N/m, mu ~ U(0.3, 0.6), "
                "gripper pitched 5 deg)"),
    "k_rim_250": ({"rim_stretch_stiffness_n_per_m": 250.0}, {}, "k_rim 250 N/m (a looser armhole band)"),
    "k_rim_1000": ({"rim_stretch_stiffness_n_per_m": 1000.0}, {}, "k_rim 1000 N/m (a stiffer armhole band)"),
    "mu_0.3": ({"friction_min": 0.3, "friction_max": 0.3}, {}, "mu fixed at 0.3 (low end)"),
    "mu_0.6": ({"friction_min": 0.6, "friction_max": 0.6}, {}, "mu fixed at 0.6 (high end)"),
    "compliance_0": ({"entry_compliance_m": 0.0}, {}, "fingertip entry compliance 0"),
    "compliance_2cm": ({"entry_compliance_m": 0.02}, {}, "fingertip entry compliance 2 cm"),
    "k_lat_75": ({"lateral_stiffness_n_per_m": 75.0}, {}, "k_lat 75 N/m (a softer rim across the limb)"),
    "k_lat_300": ({"lateral_stiffness_n_per_m": 300.0}, {}, "k_lat 300 N/m (a stiffer rim across the limb)"),
    # not a compliance: where the strap is grasped sets how far above the limb Baxter's wrist links pass; the
    # teacher holds the same strap, so its grasp rides as far above the ring centre (before the fifth session
    # this row moved the garment's hang only, which put the taught ring 3 cm below the limb axis)
    "hang_0.13": ({"hang_m": 0.13}, {"hang_m": 0.13}, "hang 13 cm (grasp 3 cm higher on the strap, garment "
                  "and teacher; not a compliance)"),
    # not a compliance: the taught gripper orientation (TeachParams.approach_pitch_deg)
    "pitch_0": ({}, {"approach_pitch_deg": 0.0}, "gripper level with the arm axis (pitch 0, before the fifth "
                "session)"),
    "pitch_10": ({}, {"approach_pitch_deg": 10.0}, "gripper pitched 10 deg down"),
}
SEED_SETS = {"dev": DEV_SEED, "held_out": HELD_OUT_SEED}


def row_specs(row: str, angles: list[float], trials: int, master_seed: int, robot: str) -> list[TrialSpec]:
    """The bench's trial specs at ``angles`` (first ``trials`` per angle) with the row's garment and teacher
    overrides."""
    garment, teacher, _ = ROWS[row]
    cfg = SweepConfig(trials_per_angle=trials, robot=robot, seed=master_seed)
    extra = {"garment_params": garment, **({"teacher_params": teacher} if teacher else {})}
    return [replace(s, method=f"sensitivity_{row}", params={**s.params, **extra}) for s in _specs(angles, cfg)]


def row_summary(records: list[dict[str, Any]], trials: int) -> dict[str, Any]:
    f6 = fig6_summary(records, trials)
    f7 = fig7_summary(records)
    stops = sum(1 for r in records if any(e[1] == "safety_stop" for e in r["events"]))
    return {"angles_deg": f6["angles_deg"], "success_rate": f6["success_rate"],
            "no_failure_range_deg": f6["no_failure_range_deg"], "arm_outcomes": f6["arm_outcomes"],
            "safety_stops": stops, "n_trials": len(records),
            "mean_peak_success_n": f7["mean_peak_success_n"], "mean_peak_failure_n": f7["mean_peak_failure_n"]}


def _cell(rate: float, trials: int) -> str:
    return f"{int(round(rate * trials))}/{trials}"


def markdown(result: dict[str, Any]) -> str:
    angles, trials = result["angles_deg"], result["trials_per_angle"]
    head = "| variant | seeds | " + " | ".join(f"{a:+g}" for a in angles) + \
        " | no-failure range | arm outcomes | safety stops | mean peak succ. / fail. [N] |"
    lines = [head, "|" + "---|" * (len(angles) + 6)]
    for row, by_set in result["rows"].items():
        for set_name, s in by_set.items():
            rates = dict(zip(s["angles_deg"], s["success_rate"], strict=True))
            cells = [_cell(rates[a], trials) if a in rates else "" for a in angles]
            lo, hi = s["no_failure_range_deg"]
            outs = ", ".join(f"{k} {v}" for k, v in sorted(s["arm_outcomes"].items()))
            peaks = " / ".join("-" if p is None else f"{p:.1f}" for p in (s["mean_peak_success_n"],
                                                                         s["mean_peak_failure_n"]))
            lines.append(f"| {ROWS[row][2]} | {set_name} | " + " | ".join(cells)
                         + f" | {lo:+g}..{hi:+g} | {outs} | {s['safety_stops']} | {peaks} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", choices=("sim", "kinematic"), default="sim")
    ap.add_argument("--trials", type=int, default=3, help="trials per angle and seed set")
    ap.add_argument("--angles", type=float, nargs="+", default=[-20.0, -15.0, -10.0, 0.0, 5.0],
                    help="relative inclinations [deg] (default: the edges of the development bench, docs/tshirt.md)")
    ap.add_argument("--rows", nargs="+", choices=list(ROWS), default=list(ROWS))
    ap.add_argument("--sets", nargs="+", choices=list(SEED_SETS), default=list(SEED_SETS))
    ap.add_argument("--out", type=Path, default=Path("out/tshirt_sensitivity"))
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    result: dict[str, Any] = {"robot": args.robot, "angles_deg": sorted(args.angles),
                              "trials_per_angle": args.trials, "rows": {}}
    with keep_pools():
        for row in args.rows:  # a row's development and held-out trials together, so a cut-short run has both
            result["rows"][row] = {}
            for set_name in args.sets:
                specs = row_specs(row, sorted(args.angles), args.trials, SEED_SETS[set_name], args.robot)
                recs = run_trials(trial_fn, specs, stream_path=args.out / f"{args.robot}_{row}_{set_name}.jsonl",
                                  n_workers=args.workers, desc=f"{row} {set_name}")
                result["rows"][row][set_name] = row_summary(recs, args.trials)
            write_json(args.out / "sensitivity.json", result)
            (args.out / "sensitivity.md").write_text(markdown(result), encoding="utf-8")
            print(markdown({**result, "rows": {row: result["rows"][row]}}), flush=True)
    print(markdown(result))


if __name__ == "__main__":
    main()

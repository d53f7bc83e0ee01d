"""Table I of seed 000 (three methods) on the development and held-out seeds, and its sensitivity to the
glove's compliance and friction parameters: the measurement behind docs/glove.md, scripted so it can be
re-run after a merge.

    PYTHONPATH=src .venv/bin/python benchmarks/glove_table1.py table --robot sim --out out/glove_t1
    PYTHONPATH=src .venv/bin/python benchmarks/glove_table1.py sensitivity --robot kinematic --trials 10 \
        --out out/glove_sens

``table``: ours, baseline 1 and baseline 2 on seeds ``--dev`` (default 0-29) and ``--held-out`` (default
1000-1029; no parameter was chosen by looking at them). ``sensitivity``: ours (and ``--methods``) on the
first ``--trials`` dev seeds with ``GloveParams.opening_compliance_m`` in {0, fitted 4.91, 6} mm, issue 12's
hand-set glove (3 mm, no catching band) and the friction
(mu and the fold's friction) scaled by {0.67, 1, 1.33}, one parameter at a time; ``--rows
"default,resettle 0"`` with ``--methods baseline_2`` compares the resettling after a backtrack with
none (``resettle_fraction`` 0: free openings stay where the jam pushed them). Trials stream to
``<out>/<label>.jsonl`` and are not re-run when found there. Prints markdown tables: successes, how the
failures ended, and the perception fallbacks and oracle reads summed over the trials.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from dressbot.experiments.runner import run_trials
from dressbot.tasks.glove.experiments import seed_range, summarise, table1_cell, table1_markdown, table1_specs
from dressbot.tasks.glove.trial import METHODS, trial_fn


def run(label: str, methods: list[str], seeds: list[int], robot: str, out: Path, workers: int,
        held_out: bool = False, glove: dict[str, float] | None = None) -> list[dict[str, Any]]:
    """Table I trials (the specs of ``dressbot glove bench``), streamed to ``<out>/<label>.jsonl``."""
    specs = table1_specs(seeds, robot, methods, held_out=held_out, params={"glove": glove} if glove else None)
    t0, c0 = time.perf_counter(), time.process_time()
    recs = run_trials(trial_fn, specs, stream_path=out / f"{label}.jsonl", n_workers=workers, desc=label,
                      progress=False)
    print(f"<!-- {label}: {len(recs)} trials, {time.perf_counter() - t0:.0f} s wall, "
          f"{time.process_time() - c0:.0f} s CPU in this process (0 if streamed) -->", flush=True)
    return recs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["table", "sensitivity"])
    ap.add_argument("--robot", default="sim", choices=["sim", "kinematic"])
    ap.add_argument("--dev", default="0-29")
    ap.add_argument("--held-out", default="1000-1029")
    ap.add_argument("--trials", type=int, default=10, help="sensitivity: first N dev seeds")
    ap.add_argument("--methods", default="ours", help="sensitivity: comma-separated methods")
    ap.add_argument("--rows", default="", help="sensitivity: comma-separated row labels (default: all but "
                    "'resettle 0', e.g. 'default,resettle 0')")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("out/glove_table1"))
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if a.what == "table":
        dev = run(f"dev_{a.robot}", list(METHODS), seed_range(a.dev), a.robot, a.out, a.workers)
        held = run(f"heldout_{a.robot}", list(METHODS), seed_range(a.held_out), a.robot, a.out, a.workers,
                   held_out=True)
        print("\n" + table1_markdown(summarise(dev + held)))
        return
    methods = a.methods.split(",")
    seeds = seed_range(a.dev)[: a.trials]
    # the default is the flex-fitted glove (compliance 4.91 mm, catching band 1.37 mm; docs/cloth.md);
    # "hand-set" is issue 12's: 3 mm and a rim caught by any tip it touches (a band wider than r + rho)
    rows = [("default (fitted 4.9 mm, band 1.4 mm, x1)", {}),
            ("hand-set (3 mm, rigid ring)", {"opening_compliance_m": 0.003, "opening_catch_band_m": 0.05}),
            ("compliance 0 mm", {"opening_compliance_m": 0.0}),
            ("compliance 6 mm", {"opening_compliance_m": 0.006}),
            ("friction x0.67", {"friction_scale": 0.67, "fold_friction_scale": 0.67}),
            ("friction x1.33", {"friction_scale": 1.33, "fold_friction_scale": 1.33}),
            ("resettle 0", {"resettle_fraction": 0.0})]
    wanted = a.rows.split(",") if a.rows else [r[0].split(" (")[0] for r in rows[:-1]]
    rows = [r for r in rows if r[0].split(" (")[0] in wanted]
    print(f"\n| glove parameters ({a.robot}, dev seeds {seeds[0]}-{seeds[-1]}) | "
          + " | ".join(methods) + " |\n|---|" + "---|" * len(methods))
    for label, glove in rows:
        tag = "sens_" + label.split(" (")[0].replace(" ", "_").replace(".", "")
        recs = run(f"{tag}_{a.robot}", methods, seeds, a.robot, a.out, a.workers, glove=glove)
        s = summarise(recs)
        print(f"| {label} | " + " | ".join(table1_cell(s, m) for m in methods) + " |", flush=True)


if __name__ == "__main__":
    main()

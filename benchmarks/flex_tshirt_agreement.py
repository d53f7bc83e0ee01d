"""Flex T-shirt trials beside reduced-order ones: outcome agreement and CPU real-time factor (issue 13).

Each trial of seed 001's Fig. 6 protocol (``tasks.tshirt.experiments.trial_fn``: the sweep's seeds, the
inclination relative to the demonstrated posture) runs twice in this process, with the reduced-order shirt
and with the flex sleeves (``--garment flex``); the script prints one JSON line per pair and a summary:
success and per-arm outcome of both, agreement, process CPU time and simulated time of each (the CPU
real-time factor of the reduced-order trial is the reference measured in the same run).

Run on demand: ``.venv/bin/python benchmarks/flex_tshirt_agreement.py --angles -30,-15,0,15,30 --dev 3
--held-out 2 --out out/flex_tshirt.jsonl``. Development seeds are the sweep's master seed 1, held-out ones
master seed 1000 (no choice was made by looking at them).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from dressbot.experiments.runner import TrialSpec
from dressbot.tasks.tshirt.experiments import DEV_SEED, EXPERIMENT, HELD_OUT_SEED, trial_fn


def seeds(master: int, angle: float, n: int) -> list[int]:
    """The Fig. 6 sweep's trial seeds at ``angle`` (``experiments._specs``)."""
    return [master * 100003 + int(round(angle * 10)) * 101 + j for j in range(n)]


def one(angle: float, seed: int, garment: str) -> tuple[dict, float]:
    params = {"relative_deg": angle, "orientation": "demo", "robot": "sim",
              **({"garment": garment} if garment != "reduced" else {})}
    t0 = time.process_time()
    r = trial_fn(TrialSpec(EXPERIMENT, "demo", seed, params))
    return {"success": r.success, "outcome": r.metrics["outcome"], "depth_m": r.metrics["depth_m"],
            "time_s": r.time_s, "peak_force_n": r.peak_force_n, "flex": r.metrics.get("flex", {})}, \
        time.process_time() - t0


def _rtf(rows: list[dict], garment: str) -> float:
    """Simulated over process CPU time of the rows' trials with ``garment``."""
    return round(sum(r[f"sim_{garment}_s"] for r in rows) / sum(r[f"cpu_{garment}_s"] for r in rows), 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--angles", default="-30,-15,0,15,30", help="relative inclinations [deg]")
    ap.add_argument("--dev", type=int, default=3, help="development trials per angle")
    ap.add_argument("--held-out", type=int, default=2, help="held-out trials per angle")
    ap.add_argument("--out", type=Path, default=Path("out/flex_tshirt.jsonl"))
    args = ap.parse_args()
    angles = [float(a) for a in args.angles.split(",")]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    from dressbot.tasks.tshirt.execution import skill_for
    from dressbot.tasks.tshirt.system import TShirtScenario

    skill_for(TShirtScenario())  # the teaching run (cached per process) outside the timed trials
    done: dict[tuple[str, float, int], dict] = {}
    if args.out.exists():  # resume: pairs already measured are kept
        for line in args.out.read_text(encoding="utf-8").splitlines():
            r = json.loads(line)
            done[(r["split"], float(r["relative_deg"]), int(r["seed"]))] = r
    rows = []
    with args.out.open("a", encoding="utf-8") as f:
        for split, master, n in (("dev", DEV_SEED, args.dev), ("held_out", HELD_OUT_SEED, args.held_out)):
            for a in angles:
                for s in seeds(master, a, n):
                    if (split, a, s) in done:
                        rows.append(done[(split, a, s)])
                        continue
                    red, cpu_r = one(a, s, "reduced")
                    flex, cpu_f = one(a, s, "flex")
                    # time_s counts from the clothing start; the reach before it (3 s) is simulated too
                    sim_s = red["time_s"] + 3.0
                    row = {"split": split, "relative_deg": a, "seed": s, "reduced": red, "flex": flex,
                           "agree_success": red["success"] == flex["success"],
                           "agree_outcome": red["outcome"] == flex["outcome"],
                           "cpu_reduced_s": round(cpu_r, 2), "cpu_flex_s": round(cpu_f, 2),
                           "sim_reduced_s": round(sim_s, 2), "sim_flex_s": round(flex["time_s"] + 3.0, 2)}
                    rows.append(row)
                    f.write(json.dumps(row) + "\n")
                    f.flush()
                    print(json.dumps({k: row[k] for k in ("split", "relative_deg", "seed", "agree_success",
                                                          "cpu_reduced_s", "cpu_flex_s")}
                                     | {"reduced": red["outcome"], "flex": flex["outcome"]}), flush=True)
    for split in ("dev", "held_out"):
        rs = [r for r in rows if r["split"] == split]
        if not rs:
            continue
        print(json.dumps({"split": split, "n": len(rs),
                          "success_reduced": sum(r["reduced"]["success"] for r in rs),
                          "success_flex": sum(r["flex"]["success"] for r in rs),
                          "agree_success": sum(r["agree_success"] for r in rs),
                          "agree_outcome": sum(r["agree_outcome"] for r in rs),
                          "cpu_rtf_reduced": _rtf(rs, "reduced"), "cpu_rtf_flex": _rtf(rs, "flex"),
                          "diverged": sum(bool(r["flex"]["flex"].get("diverged")) for r in rs)}))


if __name__ == "__main__":
    main()

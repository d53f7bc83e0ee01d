"""Speed of the glove system: the control step per arm, real-time factor of one trial per method, and the
Table I bench.

Run on demand: ``.venv/bin/python benchmarks/bench_glove.py [--table1] [--robot sim|kinematic]``. Prints
absolute numbers and ratios to a reference measured in the same run (one pure pulling update of the
glove mechanics), so results are comparable across machines. Targets (issues 3 and 11): the control
step per arm (eq. (1) through the robot protocol: controller, Jacobian, safety monitor) <= 50 us; one
trial of ours >= 10x real time on one core; the 90-trial Table I <= 5 min on 2 cores.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from dressbot.experiments.runner import TrialSpec, run_trials
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_table1
from dressbot.tasks.glove.trial import trial_fn
from dressbot.tasks.glove.world import GloveWorld


def reference_step_s(n: int = 2000) -> float:
    """Mean wall time of one pulling update of the glove mechanics [s] (the reference unit)."""
    hand = make_hand()
    m = sample_table1(hand, 0).model(hand)
    ax, x = hand.root.axis, hand.R[:, 0]
    g0 = m.wrist_opening()
    t = time.perf_counter()
    for k in range(n):
        p = g0 + 1e-5 * k * ax
        m.pull(np.stack([p + 0.03 * x, p - 0.03 * x]))
    return (time.perf_counter() - t) / n


def control_step_s(robot: str, n: int = 2000) -> tuple[float, float]:
    """Median wall time of one glove control step per arm [s]: (eq. (1) through the robot protocol with the
    Jacobian recomputed, the whole period including the physics and the world's glove)."""
    hand = make_hand()
    cfg = replace(GloveTaskConfig(), perception="ground_truth",
                  robot_backend="sim" if robot == "sim" else "kinematic")
    world = GloveWorld(hand, sample_table1(hand, 0).model(hand), cfg, 0)
    target = {a: world.tip(a) + np.array([0.0, 0.0, 0.01]) for a in ("left", "right")}
    arm = world.arms["left"]
    q0 = arm.q()
    out = []
    for k in range(n):
        # a new kinematic state, as after a physics step (the cached Jacobian is recomputed)
        if world.rig.scene is not None and robot == "sim":
            world.rig.scene.state_version += 1
        else:
            world.robot.sim.teleport(arm.name, q0 + 1e-6 * (k % 2))
        t = time.perf_counter()
        world.command_position("left", target["left"])
        out.append(time.perf_counter() - t)
    command = float(np.median(out))
    periods = []
    for _ in range(n // 4):
        t = time.perf_counter()
        for a in ("left", "right"):
            world.command_position(a, target[a])
        world.tick()
        periods.append(time.perf_counter() - t)
    world.close()
    return command, float(np.median(periods)) / 2


def one_trial(method: str, seed: int, params: dict) -> tuple[float, float, float]:
    """(wall [s], CPU time of this process [s], simulated time [s]) of one trial."""
    t, c = time.perf_counter(), time.process_time()
    r = trial_fn(TrialSpec("bench", method, seed, params))
    return time.perf_counter() - t, time.process_time() - c, r.time_s


def table1(ref: float, robot: str) -> None:
    """Wall time of the 90-trial Table I on 2 workers."""
    specs = [TrialSpec("glove.table1", m, k, {"scenario": "table1", "robot": robot}) for k in range(30)
             for m in ("ours", "baseline_1", "baseline_2")]
    out = Path("out/glove/bench_table1.jsonl")
    if out.exists():
        out.unlink()
    t = time.perf_counter()
    run_trials(trial_fn, specs, stream_path=out, n_workers=2, progress=False)
    wall = time.perf_counter() - t
    print(f"Table I ({robot}), 90 trials on 2 workers: {wall:.0f} s (target 300 s; {wall / ref:.0f} reference steps)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--table1", action="store_true", help="also time the 90-trial Table I on 2 workers")
    ap.add_argument("--robot", default="sim", choices=["sim", "kinematic"], help="robot backend")
    ap.add_argument("--methods", default="", help="comma-separated methods of the per-trial cases (default: all)")
    args = ap.parse_args()
    ref = reference_step_s()
    print(f"reference: one mechanics pulling step = {ref * 1e6:.0f} us")
    cmd, period = control_step_s(args.robot)
    print(f"control step per arm ({args.robot}): eq. (1) through the protocol {cmd * 1e6:.0f} us (target 50 us; "
          f"{cmd / ref:.2f} reference steps); whole period incl. physics and glove {period * 1e6:.0f} us per arm")
    if args.table1:
        table1(ref, args.robot)
    # warm-up (renderer, imports)
    trial_fn(TrialSpec("bench", "baseline_1", 999, {"scenario": "table1", "robot": args.robot}))
    cases = [("ours", {"scenario": "table1"}), ("baseline_1", {"scenario": "table1"}),
             ("baseline_2", {"scenario": "table1"}), ("ours", {"scenario": "misplaced", "n": 3}),
             ("hybrid", {"scenario": "fig5"}), ("vision_only", {"scenario": "fig5"})]
    if args.methods:
        cases = [c for c in cases if c[0] in args.methods.split(",")]
    print(f"{'method':<12} {'scenario':<12} {'wall [s]':>9} {'CPU [s]':>8} {'sim [s]':>8} {'x real time':>11} "
          f"{'x rt (CPU)':>10} {'wall/ref':>10}")
    for method, params in cases:
        wall = cpu = sim = 0.0
        for seed in range(args.seeds):
            w, c, s = one_trial(method, seed, {**params, "robot": args.robot})
            wall += w
            cpu += c
            sim += s
        label = params["scenario"] + (str(params.get("n", "")) or "")
        print(f"{method:<12} {label:<12} {wall / args.seeds:9.2f} {cpu / args.seeds:8.2f} {sim / args.seeds:8.1f} "
              f"{sim / wall:11.1f} {sim / cpu:10.1f} {wall / args.seeds / ref:10.0f}")


if __name__ == "__main__":
    main()

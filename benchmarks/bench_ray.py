"""Sweeps on a real two-node Ray cluster against the local process pool, in one run (on demand).

Starts a head and a worker node on this machine (``dressbot.experiments.local_cluster``, one CPU each),
then runs the same sweep on the cluster and on the local pool (two workers) and prints trials/s of both
and their ratio:

* ``--demo N``: ``demo_trial`` (no simulation; the runner's own cost per trial), default 10,000;
* ``--glove N``: kinematic-backend glove Table I trials (a few seconds each here), default 40.

Run: ``.venv/bin/python benchmarks/bench_ray.py [--demo N] [--glove N]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from dressbot.experiments.local_cluster import LocalRayCluster  # noqa: E402
from dressbot.experiments.runner import TrialSpec, demo_trial, run_trials  # noqa: E402

DRIVER = """
import json, sys, time
from dressbot.experiments.runner import TrialSpec, run_trials
import importlib
mod, name = sys.argv[1].rsplit(".", 1)
fn = getattr(importlib.import_module(mod), name)
specs = [TrialSpec(**s) for s in json.load(open(sys.argv[2]))]
t = time.perf_counter()
run_trials(fn, specs, backend="ray", address=sys.argv[3], progress=False)
print(json.dumps({"seconds": time.perf_counter() - t}))
"""


def _on_cluster(cluster: LocalRayCluster, fn: str, specs: list[TrialSpec], tmp: Path) -> float:
    path = tmp / "specs.json"
    path.write_text(json.dumps([{"experiment": s.experiment, "method": s.method, "seed": s.seed,
                                 "params": s.params} for s in specs]))
    out = subprocess.run([sys.executable, "-c", DRIVER, fn, str(path), cluster.address], env=cluster.env,
                         capture_output=True, text=True, check=True)
    return float(json.loads(out.stdout.strip().splitlines()[-1])["seconds"])


def _compare(label: str, cluster: LocalRayCluster, fn_name: str, fn, specs: list[TrialSpec], tmp: Path) -> None:
    t = time.perf_counter()
    run_trials(fn, specs, n_workers=2, progress=False)
    local_s = time.perf_counter() - t
    ray_s = _on_cluster(cluster, fn_name, specs, tmp)
    n = len(specs)
    print(f"{label:28s} {n:6d} trials | local pool x2: {n / local_s:8.1f} trials/s | Ray, 2 nodes x 1 CPU: "
          f"{n / ray_s:8.1f} trials/s | ratio Ray/local {local_s / ray_s:5.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demo", type=int, default=10_000)
    ap.add_argument("--glove", type=int, default=40)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        cluster = LocalRayCluster(tmp / "ray").start()
        try:
            cluster.add_worker()
            if args.demo:
                specs = [TrialSpec("bench.demo", "m", s, {"p_success": 0.5}) for s in range(args.demo)]
                _compare("demo_trial (runner cost)", cluster, "dressbot.experiments.runner.demo_trial", demo_trial,
                         specs, tmp)
            if args.glove:
                from dressbot.tasks.glove.trial import trial_fn

                specs = [TrialSpec("glove.table1", "ours", s, {"scenario": "table1", "robot": "kinematic"})
                         for s in range(args.glove)]
                _compare("glove Table I, kinematic", cluster, "dressbot.tasks.glove.trial.trial_fn", trial_fn,
                         specs, tmp)
        finally:
            cluster.stop()


if __name__ == "__main__":
    main()

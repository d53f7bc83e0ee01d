"""Trial functions for the runner tests, importable by worker processes (module-level, picklable)."""

from __future__ import annotations

import os
from pathlib import Path

from dressbot.experiments.runner import TrialResult, TrialSpec, demo_trial


def counting_trial(spec: TrialSpec) -> TrialResult:
    """``demo_trial``, appending the trial id to ``spec.params["log"]`` so tests can count executions.

    With ``spec.params["fail_seed"] == spec.seed`` it raises after logging, simulating a crash, as long
    as the file ``spec.params["fail_flag"]`` exists (delete it to "fix the bug" and resume).
    """
    with Path(spec.params["log"]).open("a", encoding="utf-8") as fh:
        fh.write(f"{spec.trial_id}\t{os.getpid()}\n")
    flag = spec.params.get("fail_flag")
    if spec.params.get("fail_seed") == spec.seed and flag and Path(flag).exists():
        raise RuntimeError(f"simulated crash at seed {spec.seed}")
    return demo_trial(spec)


def wrong_type_trial(spec: TrialSpec) -> dict[str, bool]:
    """Returns a plain dict instead of a TrialResult (a programming error the runner must catch)."""
    return {"success": True}


def slow_trial(spec: TrialSpec) -> TrialResult:
    """``counting_trial`` that takes ``spec.params["sleep_s"]`` of wall time (to be killed mid-sweep)."""
    import time

    time.sleep(float(spec.params.get("sleep_s", 0.05)))
    return counting_trial(spec)


def env_trial(spec: TrialSpec) -> TrialResult:
    """``counting_trial`` that also reports the worker's BLAS thread setting (``metrics["openblas"]``)."""
    res = counting_trial(spec)
    res.metrics["openblas"] = os.environ.get("OPENBLAS_NUM_THREADS", "")
    return res


def interval_trial(spec: TrialSpec) -> TrialResult:
    """``demo_trial`` that takes ``spec.params["sleep_s"]`` of wall time and appends its pid and its
    start and end (``time.monotonic``, one clock for all processes) to ``spec.params["log"]``."""
    import time

    t0 = time.monotonic()
    time.sleep(float(spec.params["sleep_s"]))
    t1 = time.monotonic()
    with Path(spec.params["log"]).open("a", encoding="utf-8") as fh:
        fh.write(f"{os.getpid()}\t{t0}\t{t1}\n")
    return demo_trial(spec)


def interval_sweep(log: str, n: int, sleep_s: float) -> list[dict]:
    """A sweep of ``n`` :func:`interval_trial` on two workers (run in a process of its own, as a section)."""
    from dressbot.experiments.runner import run_trials

    specs = [TrialSpec("test.slots", "m", s, {"log": log, "sleep_s": sleep_s}) for s in range(n)]
    return run_trials(interval_trial, specs, n_workers=2, progress=False)

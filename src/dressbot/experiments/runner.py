"""Run seeded trials on a local process pool (or Ray), streaming results to disk.

A *trial* is ``(method, config, seed) -> TrialResult``. ``trial_fn`` must be a picklable top-level
function ``trial_fn(spec: TrialSpec) -> TrialResult`` whose result depends only on the spec, so that any
trial can be replayed exactly from its seed, in any process, on any backend.

Results stream to ``<out>/trials.jsonl`` as they finish (one JSON object a line, keyed by
``trial_id``); re-running with the same file skips the finished trials, so an interrupted sweep resumes.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

from tqdm import tqdm

from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json

log = logging.getLogger(__name__)

Backend = Literal["local", "ray"]


@dataclass(frozen=True)
class TrialSpec:
    """What identifies a trial: its method, seed and configuration (JSON-serialisable parameters).

    Attributes:
        experiment: experiment name, e.g. ``"glove.table1"``.
        method: method name, e.g. ``"ours"``, ``"baseline_1"``.
        seed: the trial seed; the same spec gives the same result.
        params: other parameters (JSON-serialisable), e.g. ``{"misplaced": 2}``.
    """

    experiment: str
    method: str
    seed: int
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def trial_id(self) -> str:
        p = json.dumps(self.params, sort_keys=True, separators=(",", ":"))
        return f"{self.experiment}|{self.method}|{self.seed}|{p}"


@dataclass
class TrialResult:
    """Outcome of one trial.

    Attributes:
        success: task success by the paper's criterion.
        time_s: simulated task time [s].
        peak_force_n: peak end-effector force norm over the trial, per end effector [N].
        events: ordered list of (time [s], event name, detail) triples.
        metrics: other scalar or small list results.
    """

    success: bool
    time_s: float
    peak_force_n: dict[str, float] = field(default_factory=dict)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)


def _record(spec: TrialSpec, result: TrialResult) -> dict[str, Any]:
    rec = {"trial_id": spec.trial_id, **asdict(spec), **asdict(result)}
    rec["events"] = [list(e) for e in result.events]
    return rec


def _run_one(trial_fn: Callable[[TrialSpec], TrialResult], spec: TrialSpec) -> dict[str, Any]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    result = trial_fn(spec)
    if not isinstance(result, TrialResult):
        raise TypeError(f"trial function returned {type(result).__name__}, expected TrialResult")
    return json.loads(dumps_json(_record(spec, result), indent=None))


def load_records(path: str | Path) -> list[dict[str, Any]]:
    """Trial records from a ``trials.jsonl`` stream (a torn last line from an interruption is ignored)."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    for i, line in enumerate(p.read_text(encoding="utf-8").splitlines()):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            log.warning("%s:%d: skipping a torn or corrupt record", p, i + 1)
    return out


def run_trials(
    trial_fn: Callable[[TrialSpec], TrialResult],
    specs: Sequence[TrialSpec],
    stream_path: str | Path | None = None,
    n_workers: int | None = None,
    backend: Backend = "local",
    address: str | None = None,
    desc: str = "trials",
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run ``specs`` and return one record per spec, in the order of ``specs``.

    Args:
        trial_fn: top-level picklable ``TrialSpec -> TrialResult``.
        specs: the trials; their ``trial_id`` must be unique.
        stream_path: JSONL file to stream records to; finished trials found there are not re-run.
        n_workers: processes (default: CPU count; 1 runs in this process, useful for debugging).
        backend: ``"local"`` process pool or ``"ray"`` (``pip install dressbot[ray]``).
        address: Ray cluster address to join (default: start a local Ray runtime).
        desc: progress bar label.
        progress: show a progress bar.

    Returns:
        records: dicts with the spec fields, the result fields and ``trial_id``.
    """
    ids = [s.trial_id for s in specs]
    if len(set(ids)) != len(ids):
        raise InputError("specs: trial ids must be unique (same experiment, method, seed and params twice)")
    done: dict[str, dict[str, Any]] = {}
    stream = Path(stream_path) if stream_path else None
    if stream is not None:
        for rec in load_records(stream):
            if rec.get("trial_id") in ids:
                done[rec["trial_id"]] = rec
        stream.parent.mkdir(parents=True, exist_ok=True)
    todo = [s for s in specs if s.trial_id not in done]
    if done:
        log.info("%s: %d of %d trials already finished in %s, resuming", desc, len(done), len(specs), stream)
    workers = n_workers or os.cpu_count() or 1
    bar = tqdm(total=len(specs), initial=len(done), desc=desc, disable=not progress, unit="trial")
    fh = stream.open("a", encoding="utf-8") if stream is not None else None
    try:
        for rec in _execute(trial_fn, todo, workers, backend, address):
            done[rec["trial_id"]] = rec
            if fh is not None:
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
            bar.update(1)
    finally:
        bar.close()
        if fh is not None:
            fh.close()
    return [done[i] for i in ids]


def _execute(
    trial_fn: Callable[[TrialSpec], TrialResult],
    todo: Sequence[TrialSpec],
    workers: int,
    backend: Backend,
    address: str | None,
) -> Iterable[dict[str, Any]]:
    if not todo:
        return
    if backend == "ray":
        yield from _execute_ray(trial_fn, todo, address)
        return
    if backend != "local":
        raise InputError(f"backend: {backend!r} is not one of 'local', 'ray'")
    if workers <= 1 or len(todo) == 1:
        for spec in todo:
            yield _run_one(trial_fn, spec)
        return
    with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
        futures = [pool.submit(_run_one, trial_fn, s) for s in todo]
        for fut in as_completed(futures):
            yield fut.result()


def _execute_ray(
    trial_fn: Callable[[TrialSpec], TrialResult], todo: Sequence[TrialSpec], address: str | None
) -> Iterable[dict[str, Any]]:
    try:
        import ray
    except ModuleNotFoundError:
        raise InputError("backend 'ray' needs the optional extra: pip install 'dressbot[ray]'") from None
    started = False
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 ignore_reinit_error=True, num_cpus=None if address else os.cpu_count())
        started = True
    try:
        remote = ray.remote(_run_one)
        pending = [remote.remote(trial_fn, s) for s in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


def success_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """``{"successes": n, "trials": n, "success_rate": r}`` of a group of records (Wilson 95 % interval too)."""
    n = len(records)
    k = sum(1 for r in records if r["success"])
    rate = k / n if n else float("nan")
    lo, hi = wilson_interval(k, n)
    return {"successes": k, "trials": n, "success_rate": rate, "ci95": [lo, hi]}


def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion k/n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def write_table(records: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Write trial records as CSV (nested fields as JSON text)."""
    import csv

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    cols: list[str] = []
    for r in records:
        for k in r:
            if k not in cols:
                cols.append(k)
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in records:
            w.writerow({k: json.dumps(v) if isinstance(v, dict | list) else v for k, v in r.items()})
    return p

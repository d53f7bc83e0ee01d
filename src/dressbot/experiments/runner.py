"""Run seeded trials on a local process pool (or Ray), streaming results to disk.

A *trial* is ``(method, config, seed) -> TrialResult``. ``trial_fn`` must be a picklable top-level
function ``trial_fn(spec: TrialSpec) -> TrialResult`` whose result depends only on the spec, so that any
trial can be replayed exactly from its seed, in any process, on any backend.

Results stream to ``<out>/trials.jsonl`` as they finish (one JSON object a line, keyed by
``trial_id``); re-running with the same file skips the finished trials, so an interrupted sweep resumes.
Each record carries the :func:`code_version` that produced it, and only records of the running code
version count as finished: after a change to dressbot's sources the trials run again (the old records
stay in the file, and the newest record of a trial is the one returned).

The backend of calls that do not name one (``backend=None``) is the innermost :func:`use_backend`
context, else the environment (``DRESSBOT_BACKEND=local|ray``, ``DRESSBOT_RAY_ADDRESS``), else the local
process pool; this is how ``dressbot reproduce --backend ray`` reaches every system's sweeps.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import math
import multiprocessing
import os
import threading
from collections import deque
from collections.abc import Callable, Generator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

from tqdm import tqdm

from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json
from dressbot.core.rng import substream

log = logging.getLogger(__name__)

Backend = Literal["local", "ray"]
#: times a trial lost with its Ray node or worker (after Ray's own task retries) is submitted again
RAY_RESUBMITS = 3

_default_backend: list[tuple[Backend, str | None]] = []


@contextmanager
def use_backend(backend: Backend, address: str | None = None) -> Generator[None, None, None]:
    """Make ``backend`` (and the Ray ``address``) the default of :func:`run_trials` inside the block."""
    check_choice_backend(backend)
    _default_backend.append((backend, address))
    try:
        yield
    finally:
        _default_backend.pop()


def default_backend() -> tuple[Backend, str | None]:
    """The backend and Ray address used when :func:`run_trials` is called with ``backend=None``."""
    if _default_backend:
        return _default_backend[-1]
    env = os.environ.get("DRESSBOT_BACKEND", "local")
    check_choice_backend(env)
    return env, os.environ.get("DRESSBOT_RAY_ADDRESS") or None  # type: ignore[return-value]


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


@functools.cache
def code_version() -> str:
    """Fingerprint of the dressbot sources running now: SHA-256 over every ``.py`` file of the package
    (relative path and bytes, in sorted order), 12 hex digits. Trial records carry it so that a resumed
    sweep never mixes results of different code."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:12]


def _record(spec: TrialSpec, result: TrialResult) -> dict[str, Any]:
    rec = {"trial_id": spec.trial_id, **asdict(spec), **asdict(result), "code_version": code_version()}
    rec["events"] = [list(e) for e in result.events]
    return rec


class TrialSlots:
    """``n`` slots shared by processes through ``fcntl`` locks on files ``slot<i>`` in ``directory``.

    A slot is held as an exclusive lock on its file; the kernel drops the lock when the holder's process
    ends, so a worker that dies inside a trial (a native crash, which the runner survives by re-running
    the trials in flight) frees its slot (a semaphore would lose it for good). Picklable: the pools'
    workers get it through their initializer. Waiting polls every :attr:`POLL_S` (trials take seconds).
    """

    POLL_S = 0.02

    def __init__(self, directory: str | Path, n: int) -> None:
        self.directory, self.n = str(directory), int(n)

    def acquire(self) -> int:
        """Block until a slot is free; returns the file descriptor that holds it."""
        import fcntl
        import time

        while True:
            for i in range(self.n):
                fd = os.open(os.path.join(self.directory, f"slot{i}"), os.O_RDWR | os.O_CREAT, 0o600)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    return fd
                except BlockingIOError:
                    os.close(fd)
            time.sleep(self.POLL_S)

    @staticmethod
    def release(fd: int) -> None:
        import fcntl

        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


#: the cross-process limit of trials running at once (:func:`trial_slots`), or None: no limit
_TRIAL_SLOTS: TrialSlots | None = None
_HOLDING = threading.local()


def _set_trial_slots(slots: TrialSlots | None) -> None:
    """Pool initializer: the worker takes its trials' slots from ``slots``."""
    global _TRIAL_SLOTS
    _TRIAL_SLOTS = slots


@contextmanager
def trial_slots(n: int | None) -> Generator[None, None, None]:
    """At most ``n`` trials run at once in this process, in the worker pools it starts inside the block,
    and in the pools those workers' processes start (``None`` or 0: no limit). Run those pools' trials
    inside the block: its end removes the slots' lock files.

    ``reproduce`` runs its sections in processes of their own, each with a trial pool as large as the
    machine: four sections on two cores had ~8 trials runnable at once, each switched out every few
    milliseconds with its caches taken over by another process. With one slot per core the same trials
    run two at a time (a worker waits for a slot before its trial starts); the cores stay busy as long
    as two trials are pending anywhere, and a section's serial work (figures, forest training, teaching
    runs) runs beside them. Trials depend only on their specs, so the records are the same.
    """
    import shutil
    import tempfile

    global _TRIAL_SLOTS
    saved = _TRIAL_SLOTS
    directory = tempfile.mkdtemp(prefix="dressbot-slots-") if n else None
    _TRIAL_SLOTS = TrialSlots(directory, n) if directory and n else None
    try:
        yield
    finally:
        _TRIAL_SLOTS = saved
        if directory is not None:
            shutil.rmtree(directory, ignore_errors=True)


@contextmanager
def _trial_slot() -> Generator[None, None, None]:
    """Hold one of the :func:`trial_slots` for the time of a trial (re-entrant within a thread)."""
    slots = _TRIAL_SLOTS
    if slots is None or getattr(_HOLDING, "held", False):
        yield
        return
    fd = slots.acquire()
    _HOLDING.held = True
    try:
        yield
    finally:
        _HOLDING.held = False
        slots.release(fd)


def _run_one(trial_fn: Callable[[TrialSpec], TrialResult], spec: TrialSpec) -> dict[str, Any]:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    with _trial_slot():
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
    with p.open(encoding="utf-8") as fh:
        for i, line in enumerate(fh):
            if not line.strip():
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                log.warning("%s:%d: skipping a torn or corrupt record", p, i + 1)
    return out


def _repair_tail(path: Path) -> None:
    """Cut a torn last line (no final newline, left by a kill mid-write) so appends start on a fresh line."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with path.open("rb+") as fh:
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) == b"\n":
            return
        size = fh.seek(0, os.SEEK_END)
        pos = size
        chunk = 4096
        while pos > 0:
            start = max(0, pos - chunk)
            fh.seek(start)
            buf = fh.read(pos - start)
            nl = buf.rfind(b"\n")
            if nl >= 0:
                fh.truncate(start + nl + 1)
                log.warning("%s: cut a torn last record (%d bytes)", path, size - (start + nl + 1))
                return
            pos = start
        fh.truncate(0)


def run_trials(
    trial_fn: Callable[[TrialSpec], TrialResult],
    specs: Sequence[TrialSpec],
    stream_path: str | Path | None = None,
    n_workers: int | None = None,
    backend: Backend | None = None,
    address: str | None = None,
    desc: str = "trials",
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run ``specs`` and return one record per spec, in the order of ``specs``.

    Args:
        trial_fn: top-level picklable ``TrialSpec -> TrialResult``.
        specs: the trials; their ``trial_id`` must be unique.
        stream_path: JSONL file to stream records to; finished trials found there are not re-run.
        n_workers: processes (default: CPU count; 1 runs in this process, useful for debugging). With
            ``backend="ray"`` and no running runtime nor ``address``, the CPU count of the local Ray
            runtime started here; on Ray, ``2 * max(n_workers, cluster CPUs)`` trials are kept in flight.
        backend: ``"local"`` process pool or ``"ray"`` (``pip install dressbot[ray]``); ``None``: see
            :func:`default_backend`.
        address: Ray cluster address to join, e.g. ``"ray://head:10001"`` or ``"auto"`` (default: the
            default backend's address, else start a local Ray runtime).
        desc: progress bar label.
        progress: show a progress bar.

    Returns:
        records: dicts with the spec fields, the result fields and ``trial_id``. Every record is a JSON
        round trip of what the trial returned, so records are equal whichever backend ran them.

    Raises:
        InputError: duplicate trial ids, an unknown backend, or Ray asked for but not installed.
        Exception: the first exception a trial raises (its trial id is added as a note); the trials
            finished before it are already in ``stream_path``, so running again resumes.

    Only a bounded number of trials is in flight at a time (``2 * workers``), so a sweep of 10,000
    trials neither holds 10,000 futures nor loses more than the in-flight ones when it is killed.
    """
    if backend is None:
        backend, default_address = default_backend()
        address = address or default_address
    check_choice_backend(backend)
    ids = [s.trial_id for s in specs]
    if len(set(ids)) != len(ids):
        raise InputError("specs: trial ids must be unique (same experiment, method, seed and params twice)")
    done: dict[str, dict[str, Any]] = {}
    stream = Path(stream_path) if stream_path else None
    if stream is not None:
        wanted = set(ids)
        version = code_version()
        stale: set[str] = set()
        _repair_tail(stream)
        for rec in load_records(stream):
            if rec.get("trial_id") not in wanted:
                continue
            if rec.get("code_version") == version:
                done[rec["trial_id"]] = rec
            else:
                stale.add(rec["trial_id"])
        stale -= done.keys()
        if stale:
            log.warning("%s: %d finished trials in %s were run by another code version; running them again",
                        desc, len(stale), stream)
        stream.parent.mkdir(parents=True, exist_ok=True)
    todo = [s for s in specs if s.trial_id not in done]
    if done:
        log.info("%s: %d of %d trials already finished in %s, resuming", desc, len(done), len(specs), stream)
    workers = n_workers or 0
    bar = tqdm(total=len(specs), initial=len(done), desc=desc, disable=not progress, unit="trial")
    fh = stream.open("a", encoding="utf-8") if stream is not None else None
    results = _execute(trial_fn, todo, workers, backend, address)
    try:
        for rec in results:
            done[rec["trial_id"]] = rec
            if fh is not None:
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
            bar.update(1)
    finally:
        results.close()  # stops the pool (or Ray) now, also on an exception or Ctrl-C
        bar.close()
        if fh is not None:
            fh.close()
    return [done[i] for i in ids]


def check_choice_backend(backend: str) -> None:
    """Raise :class:`InputError` unless ``backend`` is ``"local"`` or ``"ray"``."""
    if backend not in ("local", "ray"):
        raise InputError(f"backend: {backend!r} is not one of 'local', 'ray'")


def _execute(
    trial_fn: Callable[[TrialSpec], TrialResult],
    todo: Sequence[TrialSpec],
    workers: int,
    backend: Backend,
    address: str | None,
) -> Generator[dict[str, Any], None, None]:
    if not todo:
        return
    if backend == "ray":
        yield from _execute_ray(trial_fn, todo, workers, address)
        return
    workers = workers or os.cpu_count() or 1
    if workers <= 1 or len(todo) == 1:
        for spec in todo:
            try:
                rec = _run_one(trial_fn, spec)
            except Exception as exc:
                exc.add_note(f"in trial {spec.trial_id}")
                raise
            yield rec
        return
    # forkserver, not fork: a worker forked from a process that holds a MuJoCo EGL context hangs on its
    # first render (seen when one system rendered before another system's sweep); forkserver workers
    # start from a clean server process and still start fast
    queue: deque[TrialSpec] = deque(todo)
    suspects: list[TrialSpec] = []
    while queue:
        shared = _SHARED.acquire(workers)
        pool = shared if shared is not None else new_pool(min(workers, len(queue)))
        pending: dict[Future[dict[str, Any]], TrialSpec] = {}
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    spec = queue.popleft()
                    pending[pool.submit(_run_one, trial_fn, spec)] = spec
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = False
                for fut in finished:
                    spec = pending.pop(fut)
                    try:
                        rec = _result_or_note(fut, spec)
                    except BrokenProcessPool:
                        broken = True
                        suspects.append(spec)
                        continue
                    yield rec
                if broken:
                    # a worker died (a native crash): every trial in flight is a suspect
                    suspects.extend(pending.values())
                    pending.clear()
                    log.warning("a worker process died; re-running %d trial(s) in flight one at a time",
                                len(suspects))
                    if shared is not None:
                        _SHARED.discard(pool)
                    break
        finally:
            if shared is None:
                pool.shutdown(wait=True, cancel_futures=True)
            else:  # a generator closed early (an exception, Ctrl-C): drop what this call still has queued
                for fut in pending:
                    fut.cancel()
        for spec in suspects:
            yield _run_isolated(trial_fn, spec)
        suspects.clear()


#: environment of the worker processes: one BLAS/OpenMP thread each (the pool is the parallelism; OpenBLAS's
#: spinning threads in every worker of a 2-core machine cost CPU time and give nothing)
WORKER_THREADS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def new_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool of ``workers`` forkserver processes with :data:`WORKER_THREADS_ENV` (unless the
    user's environment sets those variables), sharing this process's :func:`trial_slots`."""
    from multiprocessing import forkserver

    ctx = multiprocessing.get_context("forkserver")
    # the forkserver starts once per process with the environment of that moment; its workers inherit it
    saved = {k: os.environ.get(k) for k in WORKER_THREADS_ENV}
    os.environ.update({k: os.environ.get(k) or v for k, v in WORKER_THREADS_ENV.items()})
    try:
        forkserver.ensure_running()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if _TRIAL_SLOTS is None or getattr(_HOLDING, "held", False):
        # (a trial that starts a sweep of its own holds a slot: its workers must not wait for one)
        return ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    # the workers (and the pools they start) share this process's trial slots
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_set_trial_slots,
                               initargs=(_TRIAL_SLOTS,))


class _SharedPools:
    """Worker pools kept alive across :func:`run_trials` calls inside :func:`keep_pools` (one per size)."""

    def __init__(self) -> None:
        self.depth = 0
        self.pools: dict[int, ProcessPoolExecutor] = {}
        self.lock = threading.Lock()

    def acquire(self, workers: int) -> ProcessPoolExecutor | None:
        """The shared pool of ``workers`` processes (started on first use), or None outside keep_pools."""
        with self.lock:
            if self.depth == 0:
                return None
            pool = self.pools.get(workers)
            if pool is None or getattr(pool, "_broken", False):
                if pool is not None:
                    pool.shutdown(wait=False, cancel_futures=True)
                pool = self.pools[workers] = new_pool(workers)
            return pool

    def discard(self, pool: ProcessPoolExecutor) -> None:
        """Forget a pool that broke (a worker died); the next acquire starts a fresh one."""
        with self.lock:
            for k, v in list(self.pools.items()):
                if v is pool:
                    del self.pools[k]
        pool.shutdown(wait=True, cancel_futures=True)


_SHARED = _SharedPools()


@contextmanager
def keep_pools() -> Generator[None, None, None]:
    """Keep the local backend's worker processes alive across the :func:`run_trials` calls in the block.

    A sweep that calls :func:`run_trials` once per step (the T-shirt's Fig. 6 sweep: one call per angle)
    then starts its workers once: what a worker caches per process (a T-shirt teaching run and its learned
    DMPs, imported modules, compiled kernels) is computed once per worker instead of once per call. Trials
    depend only on their spec (the runner's contract), so the results are those of fresh workers. Calls
    from several threads may share the pools. Nested blocks reuse the outer block's pools.
    """
    with _SHARED.lock:
        _SHARED.depth += 1
    try:
        yield
    finally:
        with _SHARED.lock:
            _SHARED.depth -= 1
            pools = list(_SHARED.pools.values()) if _SHARED.depth == 0 else []
            if _SHARED.depth == 0:
                _SHARED.pools.clear()
        for pool in pools:
            pool.shutdown(wait=True, cancel_futures=True)


def _run_isolated(trial_fn: Callable[[TrialSpec], TrialResult], spec: TrialSpec, attempts: int = 2) -> dict[str, Any]:
    """Run one trial alone in a fresh worker; a trial whose worker dies every time is recorded as failed."""
    for attempt in range(attempts):
        pool = new_pool(1)
        try:
            return _result_or_note(pool.submit(_run_one, trial_fn, spec), spec)
        except BrokenProcessPool:
            log.warning("trial %s: the worker died (attempt %d of %d)", spec.trial_id, attempt + 1, attempts)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    died = TrialResult(success=False, time_s=0.0,
                       events=[(0.0, "worker_died", f"the worker process died {attempts} times (native crash)")],
                       metrics={"error": "worker_died"})
    return json.loads(dumps_json(_record(spec, died), indent=None))


def _result_or_note(fut: Future[dict[str, Any]], spec: TrialSpec) -> dict[str, Any]:
    try:
        return fut.result()
    except Exception as exc:
        exc.add_note(f"in trial {spec.trial_id}")
        raise


def _execute_ray(
    trial_fn: Callable[[TrialSpec], TrialResult],
    todo: Sequence[TrialSpec],
    workers: int,
    address: str | None,
) -> Generator[dict[str, Any], None, None]:
    try:
        import ray
    except ModuleNotFoundError:
        raise InputError(
            "backend 'ray' needs the optional extra", hint="pip install 'dressbot[ray]'"
        ) from None
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            # address="local": always a new runtime of our own, never a cluster that happens to run here
            ray.init(address="local", num_cpus=workers or os.cpu_count() or 1, **kwargs)
        started = True
    try:
        cluster_cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        window = 2 * max(workers, cluster_cpus)  # keep every CPU of the cluster busy
        remote = ray.remote(num_cpus=1)(_run_one)
        fn_ref = ray.put(trial_fn)
        queue = iter(todo)
        pending: dict[Any, TrialSpec] = {}
        for spec in queue:
            pending[remote.remote(fn_ref, spec)] = spec
            if len(pending) >= window:
                break
        retries: dict[str, int] = {}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                spec = pending.pop(ref)
                try:
                    rec = ray.get(ref)
                except ray.exceptions.RayTaskError as exc:  # the trial itself raised: stop the sweep
                    for other in pending:
                        ray.cancel(other)
                    exc.add_note(f"in trial {spec.trial_id}")
                    raise
                except ray.exceptions.RayError as exc:  # a node or worker was lost after Ray's own retries
                    retries[spec.trial_id] = retries.get(spec.trial_id, 0) + 1
                    if retries[spec.trial_id] > RAY_RESUBMITS:
                        for other in pending:
                            ray.cancel(other)
                        exc.add_note(f"in trial {spec.trial_id}, lost {retries[spec.trial_id]} times")
                        raise
                    log.warning("trial %s lost (%s); resubmitting", spec.trial_id, type(exc).__name__)
                    pending[remote.remote(fn_ref, spec)] = spec  # trials are deterministic: run it again
                    continue
                yield rec
                nxt = next(queue, None)
                if nxt is not None:
                    pending[remote.remote(fn_ref, nxt)] = nxt
    finally:
        if started:
            ray.shutdown()


def demo_trial(spec: TrialSpec) -> TrialResult:
    """A cheap deterministic trial for testing backends and resume (no simulation).

    Success is a Bernoulli draw with probability ``spec.params.get("p_success", 0.5)`` from the trial
    seed's ``"demo"`` substream; ``time_s`` and the peak force are further draws of the same stream.
    """
    rng = substream(spec.seed, "demo")
    p = float(spec.params.get("p_success", 0.5))
    success = bool(rng.random() < p)
    time_s = float(rng.uniform(5.0, 30.0))
    force_n = float(rng.gamma(2.0, 3.0))
    events = [(0.0, "start", spec.method), (time_s, "success" if success else "failure", "")]
    return TrialResult(success=success, time_s=time_s, peak_force_n={"left": force_n}, events=events,
                       metrics={"draw": float(rng.random())})


def success_summary(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """``{"successes", "trials", "success_rate", "ci95"}`` of a group of records (Wilson 95 % interval)."""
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

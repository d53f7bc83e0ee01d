"""Trial runner: local pool, streaming, resume after a crash, torn lines, Ray vs local agreement."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from _trials import counting_trial, env_trial, wrong_type_trial

from dressbot.core.errors import InputError
from dressbot.experiments.runner import (
    TrialSpec,
    demo_trial,
    keep_pools,
    load_records,
    run_trials,
    success_summary,
    wilson_interval,
    write_table,
)


def _specs(n: int, log: Path, **params: object) -> list[TrialSpec]:
    return [TrialSpec("test.sweep", "ours", seed, {"log": str(log), **params}) for seed in range(n)]


def _executions(log: Path) -> list[str]:
    return [ln.split("\t")[0] for ln in log.read_text().splitlines()] if log.exists() else []


def test_same_seed_same_record_in_process_and_pool(tmp_path: Path) -> None:
    specs = [TrialSpec("test.sweep", m, s, {"p_success": 0.3}) for m in ("a", "b") for s in range(6)]
    serial = run_trials(demo_trial, specs, n_workers=1, progress=False)
    pooled = run_trials(demo_trial, specs, n_workers=2, progress=False)
    assert serial == pooled
    assert [r["trial_id"] for r in pooled] == [s.trial_id for s in specs]  # order of specs, not of finishing
    # the seed decides the result: method "a" and "b" share seeds, hence draws
    assert [r["success"] for r in serial[:6]] == [r["success"] for r in serial[6:]]
    assert len({r["time_s"] for r in serial[:6]}) == 6


def _pids(log: Path) -> list[int]:
    return [int(ln.split("\t")[1]) for ln in log.read_text().splitlines()]


def test_keep_pools_reuses_workers_across_calls_with_the_same_records(tmp_path: Path) -> None:
    log_fresh, log_kept = tmp_path / "fresh.log", tmp_path / "kept.log"
    fresh = [run_trials(env_trial, _specs(4, log_fresh, step=k), n_workers=2, progress=False) for k in range(2)]
    with keep_pools():
        kept = [run_trials(env_trial, _specs(4, log_kept, step=k), n_workers=2, progress=False) for k in range(3)]
        with keep_pools():  # nested: the outer block's workers
            kept.append(run_trials(env_trial, _specs(4, log_kept, step=3), n_workers=2, progress=False))
    strip = [[{k: v for k, v in r.items() if k not in ("trial_id", "params")} for r in recs] for recs in fresh]
    assert [[{k: v for k, v in r.items() if k not in ("trial_id", "params")} for r in recs]
            for recs in kept[:2]] == strip  # the same results as fresh workers (the log path aside)
    assert len(set(_pids(log_fresh))) > 2  # a new pool per call
    assert len(set(_pids(log_kept))) <= 2  # the same two workers for all four calls
    assert {r["metrics"]["openblas"] for recs in kept for r in recs} == {os.environ.get("OPENBLAS_NUM_THREADS") or "1"}


def test_stream_has_one_json_record_per_trial(tmp_path: Path) -> None:
    stream = tmp_path / "trials.jsonl"
    recs = run_trials(demo_trial, [TrialSpec("e", "m", s) for s in range(5)], stream_path=stream,
                      n_workers=1, progress=False)
    lines = stream.read_text().splitlines()
    assert len(lines) == 5
    assert sorted(json.loads(ln)["trial_id"] for ln in lines) == sorted(r["trial_id"] for r in recs)
    assert {r["trial_id"]: r for r in load_records(stream)} == {r["trial_id"]: r for r in recs}


@pytest.mark.parametrize("n_workers", [1, 2])
def test_resume_after_crash_does_not_redo_finished_trials(tmp_path: Path, n_workers: int) -> None:
    stream, log = tmp_path / "trials.jsonl", tmp_path / "executions.txt"
    flag = tmp_path / "bug"
    flag.touch()
    specs = _specs(10, log, fail_seed=6, fail_flag=str(flag))
    with pytest.raises(RuntimeError, match="simulated crash") as info:
        run_trials(counting_trial, specs, stream_path=stream, n_workers=n_workers, progress=False)
    assert any("test.sweep|ours|6|" in note for note in info.value.__notes__)
    finished = {r["trial_id"] for r in load_records(stream)}
    assert finished, "trials finished before the crash must be on disk"
    assert specs[6].trial_id not in finished

    flag.unlink()  # the bug is fixed; the same trial ids resume
    log.unlink()
    records = run_trials(counting_trial, specs, stream_path=stream, n_workers=n_workers, progress=False)
    redone = _executions(log)
    assert sorted(redone) == sorted({s.trial_id for s in specs} - finished)
    assert [r["trial_id"] for r in records] == [s.trial_id for s in specs]
    assert len(load_records(stream)) == 10
    # a resumed record equals a fresh run of the same seed
    fresh = [demo_trial(s) for s in specs]
    assert [r["success"] for r in records] == [f.success for f in fresh]
    assert [r["time_s"] for r in records] == [f.time_s for f in fresh]


def test_torn_last_line_is_cut_and_its_trial_rerun(tmp_path: Path) -> None:
    stream, log = tmp_path / "trials.jsonl", tmp_path / "executions.txt"
    specs = _specs(4, log)
    run_trials(counting_trial, specs[:3], stream_path=stream, n_workers=1, progress=False)
    text = stream.read_text()
    torn = json.dumps(run_trials(demo_trial, [specs[3]], n_workers=1, progress=False)[0])[:40]
    stream.write_text(text + torn)  # killed while writing trial 3
    log.unlink()
    records = run_trials(counting_trial, specs, stream_path=stream, n_workers=1, progress=False)
    assert _executions(log) == [specs[3].trial_id]
    on_disk = [json.loads(ln)["trial_id"] for ln in stream.read_text().splitlines()]
    assert on_disk == [s.trial_id for s in specs]
    assert len(records) == 4


def test_bad_inputs_raise_input_error(tmp_path: Path) -> None:
    spec = TrialSpec("e", "m", 1)
    with pytest.raises(InputError, match="unique"):
        run_trials(demo_trial, [spec, spec], progress=False)
    with pytest.raises(InputError, match="'local', 'ray'"):
        run_trials(demo_trial, [spec], backend="dask", progress=False)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="expected TrialResult"):
        run_trials(wrong_type_trial, [spec], n_workers=1, progress=False)  # type: ignore[arg-type]


def test_success_summary_and_wilson_reference_values() -> None:
    recs = [{"success": s} for s in [True] * 23 + [False] * 7]
    summ = success_summary(recs)
    assert summ["successes"] == 23 and summ["trials"] == 30
    assert summ["success_rate"] == pytest.approx(23 / 30)
    # Wilson 95 % for 23/30, reference computed by hand: centre 0.7419, half-width 0.1448
    lo, hi = summ["ci95"]
    assert lo == pytest.approx(0.5907, abs=5e-4) and hi == pytest.approx(0.8821, abs=5e-4)
    # At k = 0 (k = n) the lower (upper) bound is 0 (1) in exact arithmetic, but centre and half-width are
    # rounded separately (a sqrt and ~6 operations on numbers <= 1.4), so they cancel only to a few ulps:
    # an exact == would depend on the rounding of this machine.
    eps = 2.0**-52  # float64 machine epsilon
    assert wilson_interval(0, 10)[0] == pytest.approx(0.0, abs=8 * eps)
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0, abs=8 * eps)


def test_write_table_round_trips_nested_fields(tmp_path: Path) -> None:
    import csv

    recs = run_trials(demo_trial, [TrialSpec("e", "m", s, {"k": [1, 2]}) for s in range(3)],
                      n_workers=1, progress=False)
    path = write_table(recs, tmp_path / "t.csv")
    rows = list(csv.DictReader(path.open()))
    assert [json.loads(r["params"]) for r in rows] == [{"k": [1, 2]}] * 3
    assert [float(r["time_s"]) for r in rows] == [r["time_s"] for r in recs]


def test_ray_and_local_backends_give_identical_records(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One Ray runtime (num_cpus=2) for the runner directly and for ``reproduce --backend ray``."""
    ray = pytest.importorskip("ray")
    from dressbot.experiments import reproduce as rep

    specs = [TrialSpec("test.ray", m, s, {"p_success": 0.6}) for m in ("ours", "baseline") for s in range(8)]
    local = run_trials(demo_trial, specs, n_workers=2, progress=False)
    monkeypatch.setattr(rep, "SECTION_MODULES", {**rep.SECTION_MODULES, "glove": "_fake_section_ok"})
    rep.reproduce("tiny", tmp_path / "local", only=["glove"], progress=False)
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        stream = tmp_path / "ray.jsonl"
        ray_recs = run_trials(demo_trial, specs, stream_path=stream, n_workers=2, backend="ray", progress=False)
        assert ray.is_initialized()  # the runner leaves a runtime it did not start alone
        outcomes, _ = rep.reproduce("tiny", tmp_path / "ray", only=["glove"], progress=False, backend="ray")
    finally:
        ray.shutdown()
    assert ray_recs == local
    assert len(load_records(stream)) == len(specs)
    assert outcomes[0].status == "ok"
    by_id = {r["trial_id"]: r for r in load_records(tmp_path / "local" / "glove" / "trials.jsonl")}
    on_ray = {r["trial_id"]: r for r in load_records(tmp_path / "ray" / "glove" / "trials.jsonl")}
    assert on_ray == by_id and len(on_ray) == 24
    local_rows = json.loads((tmp_path / "local" / "summary.json").read_text())["sections"]["glove"]["rows"]
    ray_summary = json.loads((tmp_path / "ray" / "summary.json").read_text())
    assert ray_summary["sections"]["glove"]["rows"] == local_rows
    assert ray_summary["meta"]["backend"] == "ray"


def test_sweep_killed_with_sigkill_resumes_without_redoing(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    stream, log = tmp_path / "trials.jsonl", tmp_path / "executions.txt"
    specs = _specs(400, log, sleep_s=0.05)
    script = "\n".join([
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})",
        "from _trials import slow_trial",
        "from dressbot.experiments.runner import TrialSpec, run_trials",
        f"specs = [TrialSpec('test.sweep', 'ours', s, {{'log': {str(log)!r}, 'sleep_s': 0.05}}) for s in range(400)]",
        f"run_trials(slow_trial, specs, stream_path={str(stream)!r}, n_workers=1, progress=False)",
    ])
    proc = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.monotonic() + 30
        while (not stream.exists() or len(stream.read_text().splitlines()) < 5) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # no clean-up of any kind
        proc.wait()
    finished = {r["trial_id"] for r in load_records(stream)}
    assert 5 <= len(finished) < 400
    log.unlink()
    records = run_trials(counting_trial, specs, stream_path=stream, n_workers=1, progress=False)
    redone = _executions(log)
    assert sorted(redone) == sorted({s.trial_id for s in specs} - finished)
    assert [r["trial_id"] for r in records] == [s.trial_id for s in specs]
    assert len(load_records(stream)) == 400


def test_records_of_another_code_version_are_run_again(tmp_path: Path) -> None:
    from dressbot.experiments.runner import code_version

    stream, log = tmp_path / "trials.jsonl", tmp_path / "executions.txt"
    specs = _specs(4, log)
    first = run_trials(counting_trial, specs, stream_path=stream, n_workers=1, progress=False)
    assert all(r["code_version"] == code_version() for r in first)
    # the records of seeds 1 and 3 were written by other code (an older checkout)
    lines = [json.loads(ln) for ln in stream.read_text().splitlines()]
    for rec in lines:
        if rec["seed"] in (1, 3):
            rec["code_version"] = "0123456789ab"
            rec["success"] = not rec["success"]  # and its outcome differed
    stream.write_text("".join(json.dumps(r) + "\n" for r in lines))
    log.unlink()
    again = run_trials(counting_trial, specs, stream_path=stream, n_workers=1, progress=False)
    assert sorted(_executions(log)) == sorted(s.trial_id for s in specs if s.seed in (1, 3))
    assert [r["success"] for r in again] == [r["success"] for r in first]
    assert all(r["code_version"] == code_version() for r in again)
    # a third run finds every trial current
    log.unlink()
    run_trials(counting_trial, specs, stream_path=stream, n_workers=1, progress=False)
    assert _executions(log) == []


def _intervals(log: Path) -> list[tuple[float, float]]:
    return sorted((float(a), float(b)) for _, a, b in (ln.split("\t") for ln in log.read_text().splitlines()))


def _most_at_once(intervals: list[tuple[float, float]]) -> int:
    events = sorted([(a, 1) for a, _ in intervals] + [(b, -1) for _, b in intervals])
    now = most = 0
    for _, d in events:
        now += d
        most = max(most, now)
    return most


def test_trial_slots_limit_trials_across_processes_and_keep_the_records(tmp_path: Path) -> None:
    """Two 'sections' (processes of their own, as reproduce runs them), each sweeping on two workers:
    with one slot no two trials overlap, in any of the four workers; the records are those without slots."""
    from _trials import interval_sweep

    from dressbot.experiments.runner import new_pool, trial_slots

    def run(name: str, slots: int | None) -> list[list[dict]]:
        with trial_slots(slots):
            pool = new_pool(2)
            try:
                futs = [pool.submit(interval_sweep, str(tmp_path / f"{name}{k}.log"), 3, 0.15) for k in range(2)]
                return [f.result() for f in futs]
            finally:
                pool.shutdown(wait=True)

    limited, free = run("limited", 1), run("free", None)
    strip = [[{k: v for k, v in r.items() if k not in ("trial_id", "params")} for r in recs] for recs in limited]
    assert strip == [[{k: v for k, v in r.items() if k not in ("trial_id", "params")} for r in recs] for recs in free]
    spans = _intervals(tmp_path / "limited0.log") + _intervals(tmp_path / "limited1.log")
    assert len(spans) == 6 and _most_at_once(spans) == 1
    pids = {ln.split("\t")[0] for k in range(2) for ln in (tmp_path / f"limited{k}.log").read_text().splitlines()}
    assert len(pids) >= 3  # the trials ran in the sections' workers, not in one process
    # without a limit the sections' workers overlap (so the assertion above can fail)
    assert _most_at_once(_intervals(tmp_path / "free0.log") + _intervals(tmp_path / "free1.log")) >= 2


def test_a_trial_slot_held_by_a_dead_process_is_free_again(tmp_path: Path) -> None:
    """A worker that dies inside a trial (the runner survives native crashes) must not keep its slot."""
    import fcntl
    import subprocess
    import sys

    from dressbot.experiments.runner import TrialSlots

    code = ("import sys, time; from dressbot.experiments.runner import TrialSlots; "
            f"TrialSlots({str(tmp_path)!r}, 1).acquire(); print('held', flush=True); time.sleep(120)")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                              env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        fd = os.open(tmp_path / "slot0", os.O_RDWR)
        with pytest.raises(BlockingIOError):  # taken while its holder lives
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.close(fd)
    finally:
        holder.kill()
        holder.wait()
    TrialSlots.release(TrialSlots(tmp_path, 1).acquire())  # free again: returns at once

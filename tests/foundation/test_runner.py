"""The trial runner: results by seed, streaming and resume."""

import json

from dressbot.experiments.runner import TrialResult, TrialSpec, load_records, run_trials, success_summary


def square_trial(spec: TrialSpec) -> TrialResult:
    import numpy as np

    rng = np.random.default_rng(spec.seed)
    x = float(rng.uniform())
    return TrialResult(success=x > 0.5, time_s=x, metrics={"x": x, "k": spec.params.get("k", 0)})


def test_same_seeds_same_records_serial_and_pool(tmp_path):
    specs = [TrialSpec("t", "m", s, {"k": s % 2}) for s in range(6)]
    a = run_trials(square_trial, specs, n_workers=1, progress=False)
    b = run_trials(square_trial, specs, n_workers=2, progress=False)
    assert [r["metrics"] for r in a] == [r["metrics"] for r in b]
    s = success_summary(a)
    assert s["trials"] == 6 and 0 <= s["success_rate"] <= 1


def test_resume_skips_finished_trials(tmp_path):
    stream = tmp_path / "trials.jsonl"
    specs = [TrialSpec("t", "m", s) for s in range(4)]
    run_trials(square_trial, specs[:2], stream_path=stream, n_workers=1, progress=False)
    with stream.open("a") as fh:
        fh.write('{"torn": ')  # an interrupted write
    calls = []

    def counting(spec):
        calls.append(spec.seed)
        return square_trial(spec)

    recs = run_trials(counting, specs, stream_path=stream, n_workers=1, progress=False)
    assert calls == [2, 3]
    assert [r["seed"] for r in recs] == [0, 1, 2, 3]
    assert len([r for r in load_records(stream) if "trial_id" in r]) == 4
    json.dumps(recs)


def render_trial(spec: TrialSpec) -> TrialResult:
    from dressbot.sim import CameraSpec, SceneBuilder

    w = SceneBuilder().add_camera(CameraSpec("c", pos=(0, 0, 1), width=64, height=48)).build()
    return TrialResult(success=True, time_s=float(w.camera("c").rgb().mean()))


def test_pool_workers_render_after_the_parent_rendered():
    """Regression: workers forked from a process holding an EGL context hung on their first render."""
    from dressbot.sim import CameraSpec, SceneBuilder

    w = SceneBuilder().add_camera(CameraSpec("c", pos=(0, 0, 1), width=64, height=48)).build()
    w.camera("c").rgb()
    recs = run_trials(render_trial, [TrialSpec("r", "m", s) for s in range(2)], n_workers=2, progress=False)
    assert [r["success"] for r in recs] == [True, True]


def crashing_trial(spec: TrialSpec) -> TrialResult:
    import os
    from pathlib import Path

    marker = Path(spec.params["dir"]) / f"ran-{spec.seed}"
    first_time = not marker.exists()
    marker.touch()
    if spec.seed == 3 or (spec.seed == 5 and first_time):
        os._exit(1)  # a native crash: the worker process dies
    return square_trial(spec)


def test_a_dead_worker_costs_only_its_own_trial(tmp_path):
    """Regression: a segfault in one worker (OMPL) raised BrokenProcessPool and stopped the whole sweep."""
    specs = [TrialSpec("c", "m", s, {"dir": str(tmp_path)}) for s in range(8)]
    recs = run_trials(crashing_trial, specs, n_workers=2, progress=False)
    assert [r["seed"] for r in recs] == list(range(8))
    died = [r for r in recs if r["metrics"].get("error") == "worker_died"]
    assert [r["seed"] for r in died] == [3]  # seed 5 crashed once, then ran
    assert died[0]["success"] is False and died[0]["events"][0][1] == "worker_died"
    ok = {r["seed"]: r["metrics"]["x"] for r in recs if r["seed"] != 3}
    ref = {s.seed: square_trial(s).metrics["x"] for s in specs if s.seed != 3}
    assert ok == ref

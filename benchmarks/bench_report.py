"""Timings of the trial runner backends, episode recording and viewer updates (run on demand).

    nice -n 10 .venv/bin/python benchmarks/bench_report.py [--trials 2000]

Every number is printed absolute and as a ratio to a reference measured in the same run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from dressbot.experiments.episode import EpisodeRecorder
from dressbot.experiments.runner import TrialSpec, demo_trial, run_trials
from dressbot.viewer.live import DemoSession


def _t(fn) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def bench_runner(n: int, tmp: Path) -> None:
    specs = [TrialSpec("bench", "m", s) for s in range(n)]
    ref = _t(lambda: [demo_trial(s) for s in specs])
    print(f"runner, {n} demo trials (reference: plain loop {1e6 * ref / n:.1f} us/trial)")
    for label, kw in [
        ("in-process, streamed", {"n_workers": 1, "stream_path": tmp / "a.jsonl"}),
        ("process pool x2, streamed", {"n_workers": 2, "stream_path": tmp / "b.jsonl"}),
        ("resume of a finished stream", {"n_workers": 2, "stream_path": tmp / "b.jsonl"}),
    ]:
        dt = _t(lambda kw=kw: run_trials(demo_trial, specs, progress=False, **kw))
        print(f"  {label:<36} {1e6 * dt / n:9.1f} us/trial  ({dt / ref:7.1f} x reference)  {dt:.2f} s total")
    import ray

    start = _t(lambda: ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False))
    try:
        dt = _t(lambda: run_trials(demo_trial, specs, progress=False, n_workers=2, backend="ray",
                                   stream_path=tmp / "c.jsonl"))
    finally:
        ray.shutdown()
    print(f"  {'ray x2 (runtime already up), streamed':<36} {1e6 * dt / n:9.1f} us/trial  ({dt / ref:7.1f} x "
          f"reference)  {dt:.2f} s total; ray.init took {start:.1f} s")


def bench_episode(steps: int, tmp: Path) -> None:
    s = DemoSession()
    chans = [s.step() for _ in range(steps)]
    ref = _t(lambda: [mujoco.mj_kinematics(s.model, s.data) for _ in range(steps)])
    rec = EpisodeRecorder(joint_names=s.joint_names, segments=s.SEGMENTS, force_names=["left"],
                          camera_names=["cam"], model=s.model, image_every=5)
    img = np.random.default_rng(0).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    dt = _t(lambda: [rec.record(**c) for c in chans])
    dt_img = _t(lambda: [rec.record(c["time_s"] + 1000.0, qpos=c["qpos"], images={"cam": img}) for c in chans])
    dt_save = _t(lambda: rec.save(tmp / "e.episode.npz"))
    size = (tmp / "e.episode.npz").stat().st_size
    print(f"episode, {steps} steps (reference: mj_kinematics {1e6 * ref / steps:.1f} us/step)")
    print(f"  record() without images            {1e6 * dt / steps:9.1f} us/step  ({dt / ref:5.1f} x reference)")
    print(f"  record() with a 320x240 image (1/5 kept, noise image: worst case for JPEG) "
          f"{1e6 * dt_img / steps:.1f} us/step")
    print(f"  save                               {dt_save:.3f} s; file {size / 1e3:.0f} kB for {2 * steps} steps")


def bench_viewer(steps: int) -> None:
    from dressbot.viewer.app import ViewerConfig
    from dressbot.viewer.live import LiveViewer

    s = DemoSession()
    chans = [s.step() for _ in range(steps)]
    ref = _t(lambda: [mujoco.mj_kinematics(s.model, s.data) for _ in range(steps)])
    v = LiveViewer(s.model, segments=s.SEGMENTS, force_names=["left"], config=ViewerConfig(port=0))
    try:
        dt = _t(lambda: [v.update(**c, force=True) for c in chans])
        dt_thr = _t(lambda: [v.update(**c) for c in chans])
    finally:
        v.close()
    print(f"viewer, {steps} updates, no browser connected (reference: mj_kinematics {1e6 * ref / steps:.1f} us)")
    print(f"  update() sent every step           {1e6 * dt / steps:9.1f} us/step  ({dt / ref:6.1f} x reference)")
    print(f"  update() throttled to 30 Hz        {1e6 * dt_thr / steps:9.1f} us/step  "
          f"({dt_thr / ref:6.1f} x reference)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=1000)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        bench_runner(a.trials, Path(d))
        bench_episode(a.steps, Path(d))
        bench_viewer(a.steps)


if __name__ == "__main__":
    main()

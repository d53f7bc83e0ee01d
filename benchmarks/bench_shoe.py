"""Speed of the shoe assistant's loops against the targets of issue 5 (run on demand, not a test).

    .venv/bin/python benchmarks/bench_shoe.py [--study] [--json]

Targets: skeleton -> posture -> pointing loop >= 10 Hz with room to spare; shoe recognition on a
640x480 frame < 50 ms; recognition latency < 300 ms per utterance; the whole study <= 5 minutes.
Each timing is printed in absolute units and as a ratio to a reference measured in the same run (the
RGB->HSV conversion of the same frame for perception; the utterance's own duration for speech, i.e. the
real-time factor; the 10 Hz frame period for the loop).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def _best(fn, repeats: int = 5, number: int = 1) -> float:
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t) / number)
    return min(out)


def bench_loop() -> dict[str, float]:
    import numpy as np

    from dressbot.hri.pointing import estimate_pointing
    from dressbot.hri.posture import PostureRecognizer
    from dressbot.tasks.shoe.assist import neutral_participant
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.participants import SimulatedUser

    cfg = AssistConfig()
    user = SimulatedUser(neutral_participant(), {}, cfg, np.random.default_rng(0))
    user.point_at(np.array(cfg.scene.shoe_positions()["green"]))
    shoes = {c: np.array(p) for c, p in cfg.scene.shoe_positions().items()}
    post = PostureRecognizer()
    t = [0.0]

    def step() -> None:
        t[0] += 0.1
        user.q = user.q.copy()  # a new pose every frame: FK is recomputed
        user._sk_cache = None
        f = user.tracker.observe(t[0], {1: user._skeleton()})
        if f is None:
            return
        post.update(f.joint("HipRight"), f.joint("KneeRight"), f.joint("AnkleRight"))
        e, w = f.joint("ElbowRight"), f.joint("WristRight")
        if e is not None and w is not None:
            estimate_pointing(e, w, -0.21, shoes)

    dt = _best(step, repeats=5, number=200)
    return {"loop_ms": 1e3 * dt, "loop_hz": 1.0 / dt, "loop_margin_vs_10hz": (1.0 / dt) / 10.0}


def bench_shoes() -> dict[str, float]:
    import cv2

    from dressbot.perception.shoes import ShoeRecognitionConfig, recognize_markers
    from dressbot.tasks.shoe.scene import build_scene

    s = build_scene()
    s.world.step(50)
    cam = s.world.camera("kinect1")
    rgb, depth = cam.rgb(), cam.depth()
    T = s.T_robot_camera("kinect1")
    rc = ShoeRecognitionConfig(platform_h_m=s.scene.platform_h_m)
    recognize_markers(rgb, depth, cam.K, T, rc)  # warm-up (OpenCV initialisation)
    t_rec = _best(lambda: recognize_markers(rgb, depth, cam.K, T, rc), repeats=7, number=5)
    t_hsv = _best(lambda: cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV), repeats=7, number=20)
    t_render = _best(lambda: (cam.rgb(), cam.depth()), repeats=3)
    return {"shoe_recognition_ms": 1e3 * t_rec, "hsv_conversion_ms": 1e3 * t_hsv,
            "recognition_vs_hsv_conversion": t_rec / t_hsv, "render_rgbd_ms": 1e3 * t_render,
            "frame": f"{rgb.shape[1]}x{rgb.shape[0]}"}  # type: ignore[dict-item]


def bench_speech() -> dict[str, float]:
    from dataclasses import replace

    from dressbot.hri.grammar import UTTERANCES
    from dressbot.hri.speech import RecognizerConfig, SpeechRecognizer
    from dressbot.hri.tts import synthesize

    t = time.perf_counter()
    rec = SpeechRecognizer()
    t_init = time.perf_counter() - t
    ref = SpeechRecognizer(replace(RecognizerConfig(), near_miss=False))  # phone loop only (reference)
    lat, rtf, lat_ref = [], [], []
    for u in UTTERANCES:
        a = synthesize(u)
        dt = _best(lambda a=a: rec.recognize(a), repeats=3)
        lat.append(dt)
        rtf.append(dt / a.duration_s)
        lat_ref.append(_best(lambda a=a: ref.recognize(a), repeats=3))
    return {"recognizer_init_ms": 1e3 * t_init, "recognition_latency_ms_median": 1e3 * statistics.median(lat),
            "recognition_latency_ms_max": 1e3 * max(lat), "real_time_factor_median": statistics.median(rtf),
            "near_miss_cost_ratio": statistics.median(lat) / statistics.median(lat_ref)}


def bench_study(out: Path) -> dict[str, float]:
    from dressbot.tasks.shoe.study import run_study

    res = {}
    for robot in ("kinematic", "mujoco"):
        t = time.perf_counter()
        run_study(out / robot, profile="quick", progress=False, robot=robot)
        res[f"study_quick_{robot}_s"] = time.perf_counter() - t
    res["study_mujoco_vs_kinematic"] = res["study_quick_mujoco_s"] / res["study_quick_kinematic_s"]
    res["study_mujoco_vs_5min"] = res["study_quick_mujoco_s"] / 300.0
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", action="store_true", help="also time the quick 12-participant study")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res: dict[str, object] = {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]}
    res.update(bench_loop())
    res.update(bench_shoes())
    res.update(bench_speech())
    if args.study:
        res.update(bench_study(Path("out/shoe/bench_study")))
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:36s} {v:.3f}" if isinstance(v, float) else f"{k:36s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

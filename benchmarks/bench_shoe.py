"""Speed of the shoe assistant's loops against the targets of issue 5 (run on demand, not a test).

    .venv/bin/python benchmarks/bench_shoe.py [--study] [--json]

Targets: skeleton -> posture -> pointing loop >= 10 Hz with room to spare; shoe recognition on a
640x480 frame < 50 ms; recognition latency < 300 ms per utterance; the whole study <= 5 minutes; the
robot protocol's control step per arm <= 50 us (issue 11).
Each timing is printed in absolute units and as a ratio to a reference measured in the same run (the
RGB->HSV conversion of the same frame for perception; the utterance's own duration for speech, i.e. the
real-time factor; the 10 Hz frame period for the loop; one bare ``mj_jacSite`` on the shoe world for the
control step, and the same number of bare ``mj_step`` calls for a robot step; mink's QP for the IK).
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
    from dressbot.tasks.shoe.backends import settled_scene
    from dressbot.tasks.shoe.config import AssistConfig

    s, robot = settled_scene(AssistConfig())
    cam = robot.sim.world.camera("kinect1")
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


def bench_control() -> dict[str, float]:
    """The robot protocol in the shoe study's settings (4 ms physics, 50 Hz control), both backends.

    *Control step per arm*: what :func:`dressbot.sim.motion.move_joints` does for the arm each period —
    read the joints, form the min-jerk reference command, send it through the safety monitor (on MuJoCo
    this also folds the wrench-sensor samples of the period into the estimate) — timed after a
    ``robot.step()``, as in the loop. *Robot step overhead*: ``robot.step()`` minus the same number of
    bare ``mj_step`` calls on a copy of the state (MuJoCo), or the whole step (kinematic: no physics).
    """
    import mujoco
    import numpy as np

    from dressbot.control.trajectory import minimum_jerk, minimum_jerk_rate
    from dressbot.tasks.shoe.backends import KinematicShoeBackend, SimShoeBackend
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.study import SIM_CONTROL_PERIOD_S, SIM_TIMESTEP_S

    cfg = AssistConfig()
    out: dict[str, float] = {}
    sim = SimShoeBackend(cfg, timestep_s=SIM_TIMESTEP_S, control_period_s=SIM_CONTROL_PERIOD_S)
    kin = KinematicShoeBackend(cfg, control_period_s=SIM_CONTROL_PERIOD_S)
    w = sim.robot.sim.world
    jacp, jacr = np.zeros((3, w.model.nv)), np.zeros((3, w.model.nv))
    sid = w.model.site("wam_gripper_tip").id
    t_ref = _best(lambda: mujoco.mj_jacSite(w.model, w.data, jacp, jacr, sid), repeats=7, number=2000)
    out["ref_mj_jacSite_us"] = 1e6 * t_ref
    for name, b in (("sim", sim), ("kinematic", kin)):
        robot, arm = b.robot, b.robot.arm("arm")
        q0 = arm.q()
        delta = np.full(len(q0), 0.3)
        k, T = 400, 400 * robot.control_period_s
        times = []
        for _ in range(3):
            robot.sim.teleport("arm", q0)
            for i in range(1, k + 1):
                robot.step()
                t = time.perf_counter()
                u = i / k
                q_ref = q0 + minimum_jerk(u) * delta
                v_ref = minimum_jerk_rate(u - 0.5 / k) * delta / T
                arm.command_joint_velocities(v_ref + 5.0 * (q_ref - arm.q()))
                times.append(time.perf_counter() - t)
            arm.halt()
        step = statistics.median(times)
        out[f"control_step_{name}_us"] = 1e6 * step
        out[f"control_step_{name}_vs_mj_jacSite"] = step / t_ref
        if name == "sim":
            # the same command sent straight to the world's arm after a bare world step, as the task did
            # before the protocol (the estimator's sampling and the safety filter are in both)
            direct, v = [], np.full(len(q0), 0.01)
            robot.sim.teleport("arm", q0)
            for _ in range(k):
                w.step(int(round(SIM_CONTROL_PERIOD_S / SIM_TIMESTEP_S)))
                t = time.perf_counter()
                arm.command_joint_velocities(v)
                direct.append(time.perf_counter() - t)
            arm.halt()
            out["control_step_sim_direct_command_us"] = 1e6 * statistics.median(direct)
            out["control_step_sim_protocol_overhead_us"] = 1e6 * (step - statistics.median(direct))
        t_step = _best(robot.step, repeats=5, number=200)
        out[f"robot_step_{name}_us"] = 1e6 * t_step
        if name == "sim":
            n = int(round(SIM_CONTROL_PERIOD_S / SIM_TIMESTEP_S))
            d = mujoco.MjData(w.model)
            mujoco.mj_copyData(d, w.model, w.data)
            t_raw = _best(lambda d=d, n=n: mujoco.mj_step(w.model, d, nstep=n), repeats=5, number=200)
            out["robot_step_sim_overhead_us"] = 1e6 * (t_step - t_raw)
            out["robot_step_sim_vs_bare_mj_step"] = t_step / t_raw
    # IK of the study's directional points: the damped least squares against mink's QP
    from dressbot.control.ik import solve_ik_for_robot
    from dressbot.tasks.shoe.motion import IK_DLS, IK_QP, approach_waypoints

    m = kin.motion
    pts = [m.to_world(p) for c in cfg.scene.colors
           for p in approach_waypoints(np.array(cfg.scene.shoe_positions()[c]), cfg.motion.approach_height_m)]
    kin.robot.sim.teleport("arm", m.q_home)
    for name, ik_cfg in (("dls", IK_DLS), ("mink", IK_QP)):
        t = _best(lambda ik_cfg=ik_cfg: [solve_ik_for_robot(kin.robot, "arm", p, m.R_hold, config=ik_cfg) for p in pts],
                  repeats=3)
        out[f"ik_{name}_ms_per_point"] = 1e3 * t / len(pts)
    out["ik_dls_vs_mink"] = out["ik_dls_ms_per_point"] / out["ik_mink_ms_per_point"]
    sim.close()
    return out


def bench_speech() -> dict[str, float]:
    from dressbot.hri.grammar import UTTERANCES
    from dressbot.hri.speech import SpeechRecognizer
    from dressbot.hri.tts import synthesize

    t = time.perf_counter()
    rec = SpeechRecognizer()
    t_init = time.perf_counter() - t
    lat, rtf, lat_ref = [], [], []
    for u in UTTERANCES:
        a = synthesize(u)
        dt = _best(lambda a=a: rec.recognize(a), repeats=3)
        lat.append(dt)
        rtf.append(dt / a.duration_s)
        lat_ref.append(_best(lambda a=a: rec.best_sentence(a), repeats=3))  # grammar search alone (reference)
    return {"recognizer_init_ms": 1e3 * t_init, "recognition_latency_ms_median": 1e3 * statistics.median(lat),
            "recognition_latency_ms_max": 1e3 * max(lat), "real_time_factor_median": statistics.median(rtf),
            "rejection_cost_ratio": statistics.median(lat) / statistics.median(lat_ref)}


def bench_study(out: Path) -> dict[str, float]:
    from dressbot.tasks.shoe.study import run_study

    res = {}
    for robot in ("kinematic", "sim"):
        t = time.perf_counter()
        run_study(out / robot, profile="quick", progress=False, robot=robot)
        res[f"study_quick_{robot}_s"] = time.perf_counter() - t
    res["study_sim_vs_kinematic"] = res["study_quick_sim_s"] / res["study_quick_kinematic_s"]
    res["study_sim_vs_5min"] = res["study_quick_sim_s"] / 300.0
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", action="store_true", help="also time the quick 12-participant study")
    ap.add_argument("--control", action="store_true", help="only the robot protocol (control step, robot step, IK)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res: dict[str, object] = {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]}
    res.update(bench_control())
    if args.control:
        _print(res, args.json)
        return 0
    res.update(bench_loop())
    res.update(bench_shoes())
    res.update(bench_speech())
    if args.study:
        res.update(bench_study(Path("out/shoe/bench_study")))
    _print(res, args.json)
    return 0


def _print(res: dict[str, object], as_json: bool) -> None:
    if as_json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k:36s} {v:.3f}" if isinstance(v, float) else f"{k:36s} {v}")


if __name__ == "__main__":
    sys.exit(main())

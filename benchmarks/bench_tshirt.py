"""Timings of the seed 001 T-shirt system (run on demand; not a test).

    .venv/bin/python benchmarks/bench_tshirt.py [--workspace] [--sweep]

* DMP fit + rollout of both arms (six position DMPs, the 8 s clothing part at 100 Hz) with dressbot's
  closed-form rollout, against the same work done by movement_primitives' own ``imitate`` +
  ``open_loop`` (RK4, Cython) measured in the same run. Target: <= 5 ms.
* The control step per arm, on both backends: what one period of the trial loop costs per arm in robot-
  protocol calls (``tip_pose`` + ``jacobian``, ``command_joint_velocities`` through the safety monitor,
  ``estimated_wrench``), in the controller (``WeightedResolvedRate.command``) and in ``robot.step()`` (physics
  or integration + the world-stepped T-shirt), as medians and as ratios to ``robot.step()``. Target: protocol
  overhead <= 50 us per arm.
* Teaching + learning, and one testing-phase trial (build, one depth render, IK, 11 s at 100 Hz control,
  both arms, wrench estimate) on each backend; real-time factor and ratio of the two backends.
* ``--workspace``: point-wise IK and tracking of the taught clothing path by the simulated Baxter at
  -30..+30 deg (the placement check of docs/tshirt.md).
* ``--sweep``: the Fig. 6 position-DMP sweep of the quick profile (6 trials per angle, 5 deg steps until
  success 0, development seeds) on the MuJoCo Baxter on 2 worker processes. Target: <= 3 minutes.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np


def _best_ms(fn, repeat: int = 20) -> float:
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1e3


def control_step_us(backend: str, n_periods: int = 400, clock: str = "cpu") -> dict[str, float]:
    """Median cost [us] of one control period's parts, per arm (step: per period), on ``backend``.

    ``clock``: ``"cpu"`` (this thread's CPU time, ``time.thread_time``: what the code costs, not the waits of
    a shared machine) or ``"wall"`` (``time.perf_counter``)."""
    from dressbot.control.weighted_resolved_rate import PoseTarget, TipState
    from dressbot.core.rng import substream
    from dressbot.garments.tshirt import sample_tshirt_params
    from dressbot.tasks.tshirt.execution import Tracker, hand_over_tshirt, home_position
    from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
    from dressbot.tasks.tshirt.scene import open_setup
    from dressbot.tasks.tshirt.system import TShirtScenario
    from dressbot.tasks.tshirt.teach import gripper_rotation, teacher_path

    sc = TShirtScenario()
    m = Mannequin(0.0, sc.mannequin)
    setup = open_setup(backend, sc, 0.0, 0)
    robot = setup.robot
    parts: dict[str, list[float]] = {"state": [], "controller": [], "command": [], "wrench": [], "step": []}
    try:
        trk = Tracker(robot, sc.tracking)
        n_r = int(round(sc.teacher.reach_s * sc.teacher.rate_hz))
        paths, rots = {}, {}
        for arm in ARMS:
            _, paths[arm], axis = teacher_path(m.arms[arm], sc.teacher, home_position(sc, arm), substream(0, "path"))
            rots[arm] = gripper_rotation(axis)
            trk.place(arm, paths[arm][n_r], rots[arm])
        hand_over_tshirt(robot, sample_tshirt_params(sc.garment, substream(0, "garment")), m)
        base = robot.base_pose()
        ctl = sc.tracking
        pc = time.thread_time if clock == "cpu" else time.perf_counter
        for i in range(n_periods):
            k = min(n_r + i, len(paths[ARMS[0]]) - 2)
            for arm in ARMS:
                a = robot.arm(arm)
                target = PoseTarget(base.p + base.R @ paths[arm][k + 1], base.R @ rots[arm],
                                    base.R @ (paths[arm][k + 1] - paths[arm][k]) / trk.dt_s)
                t0 = pc()
                state = TipState.from_arm(a)
                t1 = pc()
                qd = ctl.command(state, target)
                t2 = pc()
                a.command_joint_velocities(qd)
                t3 = pc()
                a.estimated_wrench()
                t4 = pc()
                parts["state"].append(t1 - t0)
                parts["controller"].append(t2 - t1)
                parts["command"].append(t3 - t2)
                parts["wrench"].append(t4 - t3)
            t0 = pc()
            robot.step()
            parts["step"].append(pc() - t0)
    finally:
        robot.close()
    return {k: float(np.median(v[20:])) * 1e6 for k, v in parts.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", action="store_true", help="also time the Fig. 6 sweep of the quick profile (~2-4 min)")
    ap.add_argument("--workspace", action="store_true",
                    help="also measure the taught path's reachability by the simulated Baxter, -30..+30 deg")
    ap.add_argument("--trials", type=int, default=3, help="trials per backend for the trial timing")
    args = ap.parse_args()

    from movement_primitives.dmp import DMP

    from dressbot.planning.dmp import DMPParams, PositionDMP
    from dressbot.tasks.tshirt.execution import run_trial, skill_for, teaching_for
    from dressbot.tasks.tshirt.system import TShirtScenario

    sc = TShirtScenario()
    for backend in ("sim", "kinematic"):
        for clock in ("cpu", "wall"):
            us = control_step_us(backend, clock=clock)
            proto = us["state"] + us["command"] + us["wrench"]
            print(f"control step per arm, {backend}, {clock} time: protocol {proto:.1f} us (state read "
                  f"{us['state']:.1f}, command {us['command']:.1f}, wrench estimate {us['wrench']:.1f}; "
                  f"target <= 50 us), controller {us['controller']:.1f} us; robot.step() {us['step']:.1f} us per "
                  "period (both arms); "
                  f"ratio protocol per arm / robot.step() = {proto / us['step']:.2f}")

    times: dict[str, tuple[float, float]] = {}
    for backend in ("sim", "kinematic"):
        t0 = time.perf_counter()
        teaching_for(sc, backend)
        sk = skill_for(sc, backend)
        teach_s = time.perf_counter() - t0
        trial_s, cpu_s, sim_s = [], [], 0.0
        for seed in range(args.trials):
            t0, c0 = time.perf_counter(), time.process_time()
            o = run_trial(sc, seed, sk, backend)
            trial_s.append(time.perf_counter() - t0)
            cpu_s.append(time.process_time() - c0)
            sim_s = float(o.t_s[-1]) + sc.reach_s
        times[backend] = (float(np.median(cpu_s)), sim_s)
        print(f"{backend}: teaching (11 s demonstration) + learning {teach_s:.2f} s; one trial ({sim_s:.1f} s "
              f"simulated): median {np.median(trial_s):.2f} s wall, {np.median(cpu_s):.2f} s CPU = "
              f"{sim_s / np.median(cpu_s):.1f}x real time per core")
    print(f"ratio of one trial's CPU time, kinematic / sim: {times['kinematic'][0] / times['sim'][0]:.2f}")

    demo = teaching_for(sc, "kinematic").demo
    t, P, _ = demo.clothing_part()
    params = DMPParams()

    def ours() -> None:
        for arm in ("left", "right"):
            PositionDMP(params).fit(t, P[arm]).rollout(dt_s=0.01)

    def library() -> None:
        for arm in ("left", "right"):
            d = DMP(3, execution_time=float(t[-1]), dt=0.01, n_weights_per_dim=params.n_basis, smooth_scaling=True,
                    alpha_y=params.damping, beta_y=params.K / params.damping)
            d.imitate(t, P[arm])
            d.open_loop()

    ms_ours = _best_ms(ours)
    ms_lib = _best_ms(library, repeat=5)
    print(f"DMP fit + rollout, both arms (6 DMPs, {len(t)} samples): {ms_ours:.2f} ms "
          f"(target <= 5 ms); movement_primitives imitate + open_loop: {ms_lib:.1f} ms "
          f"(ratio ours/library = {ms_ours / ms_lib:.3f})")

    if args.workspace:
        from dressbot.tasks.tshirt.execution import measure_workspace

        t0 = time.perf_counter()
        rows = measure_workspace(sc, tuple(float(a) for a in range(-30, 31, 5)))
        print(f"workspace of the placement ({time.perf_counter() - t0:.1f} s): inclination, arm, point-wise IK max "
              "error [mm], converged, tracking max error [mm] / approach tilt [deg]")
        for r in rows:
            print(f"  {r['inclination_deg']:+5.0f} {r['arm']:5s} {r['ik_max_error_m'] * 1e3:7.1f} "
                  f"{r['ik_converged_fraction']:.2f} {r['track_max_error_m'] * 1e3:7.1f} "
                  f"{r['track_max_tilt_deg']:5.1f}")

    if args.sweep:
        from dressbot.tasks.tshirt.experiments import PROFILES, fig6_summary, run_sweep

        cfg = PROFILES["quick"]["sweep"]
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            recs = run_sweep(cfg, Path(tmp), progress=False)
            dt = time.perf_counter() - t0
        f6 = fig6_summary(recs, cfg.trials_per_angle)
        print(f"Fig. 6 sweep on the MuJoCo Baxter ({len(recs)} trials, angles {f6['angles_deg']}): {dt:.1f} s on "
              f"{cfg.n_workers} workers (target <= 180 s; {dt / len(recs) * 1e3:.0f} ms per trial)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Timings of the seed 001 T-shirt system (run on demand; not a test).

    .venv/bin/python benchmarks/bench_tshirt.py [--sweep]

* DMP fit + rollout of both arms (six position DMPs, the 8 s clothing part at 100 Hz) with dressbot's
  closed-form rollout, against the same work done by movement_primitives' own ``imitate`` +
  ``open_loop`` (RK4, Cython) measured in the same run. Target: <= 5 ms.
* One testing-phase trial on the kinematic robot (perception, planning, 11 s of mechanics at 100 Hz).
* One trial in the MuJoCo world (build, one depth render, IK, 11 s at 100 Hz control / 500 Hz physics,
  both Baxter arms, wrench estimate) and the world teaching run; ratio to the kinematic trial.
* ``--workspace``: point-wise IK and resolved-rate tracking of the taught clothing path by the simulated
  Baxter at -30..+30 deg (the placement check of docs/tshirt.md).
* ``--sweep``: the Fig. 6 position-DMP sweep of the quick profile (6 trials per angle, 5 deg steps
  until success 0) in the world on 2 worker processes. Target: <= 3 minutes.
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sweep", action="store_true", help="also time the full Fig. 6 sweep (~1-3 min)")
    ap.add_argument("--workspace", action="store_true",
                    help="also measure the taught path's reachability by the simulated Baxter, -30..+30 deg")
    args = ap.parse_args()

    from movement_primitives.dmp import DMP

    from dressbot.planning.dmp import DMPParams, PositionDMP
    from dressbot.tasks.tshirt.system import TShirtScenario, learn, run_trial, skill_for
    from dressbot.tasks.tshirt.teach import teach

    demo = teach(0)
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

    sc = TShirtScenario()
    skill = skill_for(sc)
    learn(demo)  # warm imports
    trial_ms = []
    for seed in range(5):
        t0 = time.perf_counter()
        run_trial(sc, seed, skill)
        trial_ms.append((time.perf_counter() - t0) * 1e3)
    print(f"one trial (perception + plan + 11 s of mechanics at 100 Hz, both arms): median {np.median(trial_ms):.0f} ms"
          f" (ratio to the DMP fit + rollout: {np.median(trial_ms) / ms_ours:.0f}x)")

    from dressbot.tasks.tshirt import sim_backend

    t0 = time.perf_counter()
    sim_sk = sim_backend.sim_skill_for(sc)
    teach_s = time.perf_counter() - t0
    world_ms = []
    for seed in range(3):
        t0 = time.perf_counter()
        sim_backend.run_trial_sim(sc, seed, sim_sk)
        world_ms.append((time.perf_counter() - t0) * 1e3)
    print(f"world teaching (11 s demonstration) + learning: {teach_s:.2f} s; one world trial: median "
          f"{np.median(world_ms):.0f} ms (ratio to the kinematic trial: "
          f"{np.median(world_ms) / np.median(trial_ms):.1f}x)")

    if args.workspace:
        t0 = time.perf_counter()
        rows = sim_backend.measure_workspace(sc, tuple(float(a) for a in range(-30, 31, 5)))
        print(f"workspace of the placement ({time.perf_counter() - t0:.1f} s): inclination, arm, point-wise IK max "
              "error [mm], converged, resolved-rate tracking max error [mm] / approach tilt [deg]")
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
        print(f"full Fig. 6 sweep ({len(recs)} trials, angles {f6['angles_deg']}): {dt:.1f} s on "
              f"{cfg.n_workers} workers (target <= 180 s; {dt / len(recs) * 1e3:.0f} ms per trial)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``dressbot demo``: both Baxter arms track Cartesian waypoint paths (resolved-rate control, eq. (1)).

Writes ``out/demo/frame.png`` (rendered scene), ``out/demo/tracking.png`` (paths and errors) and
``out/demo/summary.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np


def run_demo(out_dir: Path, seed: int = 0, duration_s: float = 6.0, progress: bool = True) -> dict[str, Any]:
    """Run the world demo and write its outputs; returns the summary."""
    from PIL import Image
    from tqdm import tqdm

    from dressbot.control import CartesianWaypoints, ResolvedRateController
    from dressbot.core.io import write_json
    from dressbot.sim import SceneBuilder

    world = SceneBuilder().add_robot("baxter", pos=(0.0, 0.0, 0.93)).build(seed=seed)
    start_q = {"left": (-0.3, -0.6, -0.4, 1.6, 0.3, 0.6, 0.0), "right": (0.3, -0.6, 0.4, 1.6, -0.3, 0.6, 0.0)}
    paths: dict[str, CartesianWaypoints] = {}
    R_hold: dict[str, np.ndarray] = {}
    for name, q in start_q.items():
        arm = world.arm(name)
        arm.set_q(q)
        p0, R0 = arm.tip_pose()
        R_hold[name] = R0
        side = 1.0 if name == "left" else -1.0
        square = np.array([[0, 0, 0], [0.1, 0, 0], [0.1, -0.15 * side, 0], [0.1, -0.15 * side, 0.15],
                           [0, 0, 0.15], [0, 0, 0]]) + p0
        paths[name] = CartesianWaypoints(square, speed_m_s=0.12)
    ctl = ResolvedRateController(gain_per_s=4.0)
    dt = 0.01
    n_steps = int(duration_s / dt)
    log: dict[str, list[list[float]]] = {n: [] for n in paths}
    errors: dict[str, list[float]] = {n: [] for n in paths}
    for k in tqdm(range(n_steps), desc="demo", disable=not progress, unit="step"):
        t = k * dt
        for name, path in paths.items():
            arm = world.arm(name)
            sample = path.at(t)
            qd = ctl.command(arm, sample.p, R_hold[name], v_ff=np.concatenate([sample.v, np.zeros(3)]))
            arm.command_joint_velocities(qd)
        world.step(int(round(dt / world.timestep_s)))
        for name, path in paths.items():
            p = world.arm(name).tip_pose().p
            log[name].append(p.tolist())
            errors[name].append(float(np.linalg.norm(p - path.at(t + dt).p)))
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = world.render_free(lookat=(0.6, 0.0, 1.1), distance_m=2.6, azimuth_deg=200.0, elevation_deg=-20.0)
    Image.fromarray(frame).save(out_dir / "frame.png")
    _plot(out_dir / "tracking.png", paths, log, errors, dt)
    summary = {
        "duration_s": duration_s, "control_period_s": dt, "gain_per_s": 4.0, "seed": seed,
        "rms_tracking_error_mm": {n: float(np.sqrt(np.mean(np.square(e))) * 1000) for n, e in errors.items()},
        "max_tracking_error_mm": {n: float(np.max(e) * 1000) for n, e in errors.items()},
        "outputs": ["frame.png", "tracking.png"],
    }
    write_json(out_dir / "summary.json", summary)
    world.close()
    return summary


def _plot(path: Path, paths: dict[str, Any], log: dict[str, list[list[float]]],
          errors: dict[str, list[float]], dt: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, pts in log.items():
        P = np.asarray(pts)
        W = paths[name].points
        axes[0].plot(W[:, 1], W[:, 2], "k--", lw=1)
        axes[0].plot(P[:, 1], P[:, 2], label=f"{name} arm")
        t = np.arange(len(errors[name])) * dt
        axes[1].plot(t, np.asarray(errors[name]) * 1000, label=f"{name} arm")
    axes[0].set_xlabel("y [m]")
    axes[0].set_ylabel("z [m]")
    axes[0].set_title("grasp-point paths (dashed: reference)")
    axes[0].axis("equal")
    axes[0].legend()
    axes[1].set_xlabel("time [s]")
    axes[1].set_ylabel("tracking error [mm]")
    axes[1].set_title("resolved-rate tracking, seed 000 eq. (1)")
    axes[1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _main(args: argparse.Namespace) -> int:
    summary = run_demo(Path(args.out), seed=args.seed, duration_s=args.duration, progress=not args.json)
    if args.json:
        print(json.dumps(summary))
    else:
        for n, e in summary["rms_tracking_error_mm"].items():
            print(f"{n} arm: RMS tracking error {e:.2f} mm (max {summary['max_tracking_error_mm'][n]:.2f} mm)")
        print(f"wrote {args.out}/frame.png, tracking.png, summary.json")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/demo", help="output directory")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=6.0, help="simulated seconds")
    parser.add_argument("--json", action="store_true")
    parser.set_defaults(func=_main)

"""``dressbot glove run|bench``: one trial with a contact sheet and force plot, or the three experiments."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dressbot.core.io import dumps_json
from dressbot.tasks.remote import ROS, add_ros_master_argument, check_ros_arguments


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="glove_command")
    run = sub.add_parser("run", help="run one trial, print the primitive sequence, write a contact sheet")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--method", default="ours", choices=["ours", "baseline_1", "baseline_2"])
    run.add_argument("--perception", default="image", choices=["image", "ground_truth"])
    run.add_argument("--robot", default="sim", choices=["sim", "kinematic", ROS],
                     help="sim: Baxter in MuJoCo (default); kinematic: the kinematic dual arm; ros: a Baxter over "
                          "ROS (real, or `dressbot ros serve`; docs/ros.md)")
    add_ros_master_argument(run)
    run.add_argument("--garment", default="reduced", choices=["reduced", "flex"],
                     help="the world's glove: the reduced-order model (default) or MuJoCo flex cloth (docs/cloth.md)")
    run.add_argument("--out", type=Path, default=Path("out/glove"))
    run.add_argument("--json", action="store_true", help="print the trial record as JSON")
    run.add_argument("--episode", type=Path, default=None,
                     help="also record the trial to this .episode.npz (replay: dressbot view PATH)")
    run.add_argument("--no-pictures", action="store_true",
                     help="skip the scene filmstrip PNG and animated GIF (written by default; needs --robot sim)")
    run.set_defaults(func=_run)
    bench = sub.add_parser("bench", help="Table I, Fig. 4 and Fig. 5 of seed 000")
    bench.add_argument("--trials", type=int, default=None, help="trials per Table I method (paper: 30); "
                       "Fig. 4 uses trials/3 per count and Fig. 5 4*trials/3 per controller")
    bench.add_argument("--profile", default="full", choices=["tiny", "quick", "full"])
    bench.add_argument("--seed", type=int, default=0, help="first development seed")
    bench.add_argument("--held-out", default=None, metavar="SEED|none",
                       help="first held-out seed, run with the same trial counts beside the development seeds "
                            "(default: 1000 for the quick and full profiles, none for tiny; 'none': no held-out)")
    bench.add_argument("--workers", type=int, default=None)
    bench.add_argument("--robot", default=None, choices=["sim", "kinematic", ROS],
                       help="robot backend of every experiment (default: the profile's choice; ros: one trial "
                            "after the other on a Baxter over ROS)")
    add_ros_master_argument(bench)
    bench.add_argument("--garment", default="reduced", choices=["reduced", "flex"],
                       help="the world's glove of every trial (flex: cloth, ~50x slower; use a separate --out)")
    bench.add_argument("--out", type=Path, default=Path("out/glove"))
    bench.add_argument("--json", action="store_true")
    bench.add_argument("--fresh", action="store_true", help="ignore finished trials in the stream")
    bench.set_defaults(func=_bench)


def _run(args: argparse.Namespace) -> int:
    from dataclasses import asdict, replace

    from dressbot.experiments.filmstrip import label_from_events, record_scenes, write_trial_pictures
    from dressbot.tasks.glove.config import GloveTaskConfig
    from dressbot.tasks.glove.report import (
        FILMSTRIP,
        contact_sheet,
        force_plot,
        primitive_frames,
        primitive_label,
        ranking,
    )
    from dressbot.tasks.glove.trial import make_scenario, run_trial

    check_ros_arguments(args)
    cfg = replace(GloveTaskConfig(), perception=args.perception, robot_backend=args.robot, garment=args.garment)
    pictures = not args.no_pictures and args.robot == "sim"
    with record_scenes(FILMSTRIP) as rec:
        result, world = run_trial(args.method, make_scenario({"scenario": "table1"}, args.seed), args.seed, cfg,
                                  record_frames=True, episode_path=args.episode)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = (f"run_{args.seed}" + ("" if args.method == "ours" else f"_{args.method}")
            + ("_flex" if args.garment == "flex" else ""))
    frames = world.log.frames
    film = None
    if pictures:
        label_at = label_from_events(world.log.events, primitive_label)
        rec.relabel(lambda t: label_at(t) or ("" if args.method == "ours" else args.method))
        ending = "success" if result.success else f"failure ({result.metrics['terminated']})"
        film = write_trial_pictures(rec, args.out, stem,
                                    f"glove trial seed {args.seed} ({args.method}): {ending}", ending,
                                    events=world.log.events, label_kind="primitive")
        frames = primitive_frames(rec, world.log.events)
    sheet = contact_sheet(frames, args.out / f"{stem}_contact_sheet.png", result.metrics["initial"],
                          result.metrics["final_contains"])
    plot = force_plot(world.log, args.out / f"{stem}_forces.png", rec.forces if pictures else None)
    if args.json:
        print(dumps_json(asdict(result)))
        return 0
    m = result.metrics
    print(f"glove trial seed {args.seed} ({args.method}, robot={args.robot}, perception={args.perception}): "
          f"{'SUCCESS' if result.success else 'FAILURE'} in {result.time_s:.1f} s simulated")
    print(f"initial: glove fingers contain {m['initial']['contains']}, fold {m['initial']['fold_deg']} deg")
    for k, s in enumerate(m["sequence"], 1):
        print(f"{k:2d}. t={s.get('t_s', 0):6.1f}s {s['primitive']:<16} {s['component']:<7} "
              f"because {s.get('reason', '-')}; -> {s.get('outcome', '')}")
        ranked = ranking(s.get("reason", ""))
        if ranked:
            print("    Algorithm 1 ranking (misalignment F, largest first): "
                  + " > ".join(f"{n} {v:.0f} px" for n, v in ranked) + f" -> {s['primitive']} on {s['component']}")
    c = m["counts"]
    print("primitives: " + ", ".join(f"{n} x{c.get(n, 0)}" for n in ("pulling", "angle_alignment", "base_to_tip")))
    print(f"terminated: {m['terminated']}; peak forces {result.peak_force_n} N; errors {m['errors_m']}")
    if "flex" in m:
        fl = m["flex"]
        print(f"flex glove ({fl['parts']}, {fl['vertices']} vertices, cloth at {fl['cloth_real_time_factor']}x "
              f"real time): glove fingers " + ", ".join(f"{k} {v}" for k, v in fl["fingers"].items())
              + (f"; DIVERGED: {fl['diverged']}" if fl["diverged"] else ""))
    print(f"wrote {sheet} and {plot}" + (f"; episode {args.episode} (dressbot view {args.episode})"
                                          if args.episode else ""))
    if film is not None:
        print(f"wrote {film.filmstrip} and {film.animation} ({film.n_frames} scene samples); replay: "
              f"dressbot view {film.extra['episode']}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from dressbot.tasks.glove.experiments import PROFILES, held_out_seed, run_bench

    check_ros_arguments(args)
    if args.robot == ROS:
        args.workers = 1  # one robot, one trial at a time
    plan = PROFILES[args.profile]
    if args.trials is not None:
        t = max(1, args.trials)
        plan = replace(plan, table1_trials=t, fig4_trials=max(1, round(t / 3)), fig5_trials=max(1, round(4 * t / 3)))
    plan = replace(plan, seed=args.seed, garment=args.garment)
    if args.held_out is not None:
        plan = replace(plan, held_out_seed=None if args.held_out.strip().lower() == "none"
                       else held_out_seed(args.held_out))
    if args.robot is not None:
        plan = replace(plan, table1_robot=args.robot, fig4_robot=args.robot, fig5_robot=args.robot)
    summary, _, figs = run_bench(plan, args.out, progress=True, n_workers=args.workers, resume=not args.fresh)
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
        return 0
    print((args.out / "comparison.md").read_text(encoding="utf-8"))
    for p, _ in figs:
        print(f"wrote {p}", file=sys.stderr)
    return 0

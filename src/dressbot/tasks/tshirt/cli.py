"""``dressbot tshirt teach|learn|run|bench`` (seed 001)."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from dressbot.core.io import dumps_json, write_json
from dressbot.tasks.remote import ROS, add_ros_master_argument, check_ros_arguments

#: the time base of ``tshirt run``'s output (text and JSON)
TIME_BASE = "s since the start of dressing (t = 0: the arms start the reach, T-shirt in the grippers)"


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="tshirt_command")
    p = sub.add_parser("teach", help="record a scripted kinesthetic demonstration (CSV)")
    p.add_argument("--out", type=Path, default=Path("demo.csv"), help="demonstration file to write")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--inclination", type=float, default=0.0, help="mannequin arm inclination [deg]")
    p.add_argument("--robot", choices=("sim", "kinematic", ROS), default="sim",
                   help="record from the MuJoCo Baxter's arms (default), the kinematic Baxter (ablation), or a "
                        "Baxter over ROS guided by the served simulator's teacher (`dressbot ros serve --robot "
                        "baxter --camera-rate 5`; docs/ros.md)")
    add_ros_master_argument(p)
    p.set_defaults(func=_teach)
    p = sub.add_parser("learn", help="learn the six position DMPs from a demonstration")
    p.add_argument("demo", type=Path)
    p.add_argument("--out", type=Path, default=Path("dmp.json"))
    p.add_argument("--n-basis", type=int, default=30, help="Gaussian basis functions per DMP")
    p.add_argument("--K", type=float, default=None, help="spring constant K (D = 2 sqrt(K))")
    p.add_argument("--fit", choices=("lwr", "lstsq"), default="lwr",
                   help="weights by locally weighted regression (seed 001, default) or least squares (eq. (8)'s "
                        "global minimum)")
    p.set_defaults(func=_learn)
    p = sub.add_parser("run", help="one testing-phase trial at an inclination")
    p.add_argument("--skill", type=Path, default=None, help="dmp.json from 'learn' (default: teach + learn now)")
    p.add_argument("--inclination", type=float, default=0.0, help="mannequin arm inclination [deg]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--orientation", choices=("demo", "quaternion_dmp"), default="demo")
    p.add_argument("--detect", type=float, default=None, metavar="N",
                   help="stop and back off when the filtered force exceeds N newtons")
    p.add_argument("--robot", choices=("sim", "kinematic", ROS), default="sim",
                   help="the MuJoCo Baxter (default), the kinematic Baxter (ablation, see docs/tshirt.md), or a "
                        "Baxter over ROS (`dressbot ros serve --robot baxter --camera-rate 5`; docs/ros.md)")
    add_ros_master_argument(p)
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.add_argument("--out", type=Path, default=Path("out/tshirt"),
                   help="directory of the pictures: filmstrip PNG, animated GIF, 3-D trajectories, force profile")
    p.add_argument("--no-pictures", action="store_true", help="write no pictures")
    p.add_argument("--garment", choices=("reduced", "flex"), default="reduced",
                   help="the world's T-shirt: the reduced-order model (default) or MuJoCo flex sleeves "
                        "(docs/cloth.md; ~5x slower)")
    p.add_argument("--demo", type=Path, default=None,
                   help="with --skill: the demonstration CSV it was learned from, drawn in the 3-D plot")
    p.set_defaults(func=_run)
    p = sub.add_parser("bench", help="Fig. 6 sweep, Fig. 7 profiles and the detector (out/tshirt/)")
    p.add_argument("--profile", choices=("tiny", "quick", "full"), default="quick")
    p.add_argument("--out", type=Path, default=Path("out/tshirt"))
    p.add_argument("--robot", choices=("sim", "kinematic", ROS), default="sim",
                   help="trials in the MuJoCo world (default; quick/full add the kinematic ablation), kinematic only, "
                        "or every part over ROS against `dressbot ros serve` (one trial after the other; docs/ros.md)")
    add_ros_master_argument(p)
    p.add_argument("--json", action="store_true", help="print the summary JSON on stdout")
    p.add_argument("--garment", choices=("reduced", "flex"), default="reduced",
                   help="the world's T-shirt of every trial (flex: cloth sleeves, ~5x slower, no kinematic "
                        "ablation; use a separate --out)")
    p.set_defaults(func=_bench)


def _teach(args: argparse.Namespace) -> int:
    from dressbot.tasks.tshirt.execution import teach_run
    from dressbot.tasks.tshirt.system import TShirtScenario
    from dressbot.tasks.tshirt.trajectory import write_demonstration

    check_ros_arguments(args)
    st = teach_run(replace(TShirtScenario(), demo_inclination_deg=args.inclination), args.seed, args.robot)
    demo = st.demo
    print(f"taught on the {args.robot} robot: armholes {st.outcome}, tip off the teacher's path by <= "
          f"{st.tracking_error_m * 1000:.1f} mm", file=sys.stderr)
    write_demonstration(args.out, demo)
    print(f"wrote {args.out}: {len(demo.t_s)} samples, clothing part from {demo.clothing_start_s:.2f} s",
          file=sys.stderr)
    return 0


def _learn(args: argparse.Namespace) -> int:
    from dressbot.tasks.tshirt.system import default_dmp, learn, reproduction_error
    from dressbot.tasks.tshirt.trajectory import load_demonstration

    params = replace(default_dmp(), n_basis=args.n_basis, regression="lwr" if args.fit == "lwr" else "least_squares")
    if args.K is not None:
        params = replace(params, K=args.K)
    demo = load_demonstration(args.demo)
    skill = learn(demo, params)
    write_json(args.out, skill.to_dict())
    name = "LWR" if args.fit == "lwr" else "least squares"
    print(f"wrote {args.out}: 6 DMPs ({params.n_basis} basis functions each, weights by {name})", file=sys.stderr)
    for arm, e in reproduction_error(skill, demo).items():
        f = ", ".join(f"{v * 1000:.2f}" for v in e.forcing_rmse_m)
        print(f"  {arm} arm: DMP rollout vs the recorded demonstration: RMS {e.rms_m * 1000:.1f} mm, max "
              f"{e.max_m * 1000:.1f} mm; forcing-term fit RMSE (x, y, z) {f} mm", file=sys.stderr)
    from dressbot.tasks.tshirt.report import trajectory_plot

    png = trajectory_plot(skill, None, args.out.with_name(args.out.stem + "_fit.png"), demo,
                          f"DMPs learned from {args.demo.name} ({name}): demonstration and rollout")
    print(f"wrote {png}", file=sys.stderr)
    return 0


def _run(args: argparse.Namespace) -> int:
    from dressbot.experiments.filmstrip import record_scenes, write_trial_pictures
    from dressbot.tasks.tshirt.execution import run_trial, skill_for, teaching_for
    from dressbot.tasks.tshirt.report import FILMSTRIP, force_profile_plot, phase_labeller, trajectory_plot
    from dressbot.tasks.tshirt.system import TShirtScenario, load_skill
    from dressbot.tasks.tshirt.trajectory import load_demonstration

    check_ros_arguments(args)
    learned_on = args.robot  # over ROS: a demonstration taught over ROS first (tshirt teach --robot ros)
    sc = replace(TShirtScenario(), inclination_deg=args.inclination, orientation=args.orientation,
                 detector_threshold_n=args.detect, garment_model=args.garment)
    if args.garment == "flex" and args.robot == ROS:
        from dressbot.core.errors import InputError

        raise InputError("--garment flex: a served T-shirt scene has the reduced-order shirt only")
    skill = load_skill(args.skill) if args.skill is not None else None
    pictures = not args.no_pictures
    with record_scenes(FILMSTRIP) as rec:
        o = run_trial(sc, args.seed, skill, args.robot)
    written: list[Path] = []
    if pictures:
        stem = f"run_{args.seed}_{args.inclination:+g}deg" + ("_flex" if args.garment == "flex" else "")
        verdict = "success" if o.success else "failure: " + ", ".join(f"{a} {v}" for a, v in o.outcome.items())
        cloth = ", flex T-shirt" if args.garment == "flex" else ""
        title = (f"T-shirt trial seed {args.seed}, inclination {args.inclination:+g} deg ({args.robot}{cloth}): "
                 f"{verdict}")
        demo = teaching_for(sc, learned_on).demo if skill is None else (
            load_demonstration(args.demo) if args.demo is not None else None)
        written += [trajectory_plot(skill or skill_for(sc, learned_on), o, args.out / f"{stem}_trajectories.png",
                                    demo, title),
                    force_profile_plot(o, args.out / f"{stem}_forces.png", args.detect, title)]
        if rec.samples and args.robot != ROS:  # over ROS the recorder saw the demonstration's world only
            rec.relabel(phase_labeller(sc.reach_s, o.events, o.detected_s))
            film = write_trial_pictures(rec, args.out, stem, title, verdict, events=o.events)
            written += [film.filmstrip, film.animation, film.extra["episode"]]
    # one time base for every time printed: seconds since the start of dressing (the arms start the reach
    # with the T-shirt in the grippers); the trial's own profiles count from the clothing start
    c0 = sc.reach_s
    peak = {a: float(v.max()) for a, v in o.force_norm_n.items()}
    peak_t = {a: c0 + float(o.t_s[int(v.argmax())]) for a, v in o.force_norm_n.items()}

    def shift(t: float | None) -> float | None:
        return None if t is None else c0 + t

    result = {"time_base": TIME_BASE, "success": o.success, "outcome": o.outcome, "depth_m": o.depth_m,
              "clothing_start_s": c0, "end_s": c0 + float(o.t_s[-1]),
              "peak_force_n": peak, "peak_force_at_s": peak_t,
              "failure_onset_s": shift(o.failure_onset_s), "detected_s": shift(o.detected_s),
              "landmark_error_m": o.landmark_error_m, "calibration_rms_m": o.calibration_rms_m,
              "tracking_error_m": o.tracking_error_m, "robot": args.robot,
              "events": [[t, e, d] for t, e, d in o.events], "pictures": [str(p) for p in written],
              "garment": args.garment, **({"flex": o.flex} if o.flex else {})}
    if args.json:
        print(dumps_json(result))
    else:
        print(f"{'success' if o.success else 'failure'}: {o.outcome}; peak force (median-filtered estimate) "
              + ", ".join(f"{a} {v:.1f} N at {peak_t[a]:.2f} s" for a, v in peak.items()))
        print(f"times: {TIME_BASE}; clothing part from {c0:.2f} s, trial ends at {c0 + float(o.t_s[-1]):.2f} s")
        if o.failure_onset_s is not None:
            print(f"  failure onset (mechanics) at {c0 + o.failure_onset_s:.2f} s")
        for t, e, d in o.events:
            print(f"  {t:6.2f} s  {e} {d}".rstrip())
        print(f"landmark error {o.landmark_error_m * 100:.1f} cm, calibration RMS {o.calibration_rms_m * 1000:.1f} mm, "
              f"tracking error {o.tracking_error_m * 1000:.1f} mm")
        if o.flex:
            fl = o.flex
            print(f"flex T-shirt ({fl['vertices']} vertices): cloth stepped at {fl['cloth_real_time_factor']}x real "
                  f"time{'; diverged: ' + fl['diverged'] if fl['diverged'] else ''}")
        for p in written:
            print(f"wrote {p}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from dressbot.tasks.tshirt.experiments import comparison_markdown, run_bench

    check_ros_arguments(args)
    if args.garment == "flex" and args.robot == ROS:
        from dressbot.core.errors import InputError

        raise InputError("--garment flex: a served T-shirt scene has the reduced-order shirt only")
    summary = run_bench(args.profile, args.out, progress=True, robot=args.robot, garment=args.garment)
    if args.json:
        f6, f7, det = summary["fig6"], summary["fig7"], summary["detector"]
        out = {"fig6": {"angles_deg": f6["angles_deg"], "success_rate": f6["success_rate"],
                        "trials_per_angle": f6["trials_per_angle"]},
               "fig7": f7, "detector": {"auc": det["auc"], "median_delay_s": det["median_delay_s"],
                                        "auc_excluding_missed": det["auc_excluding_missed"],
                                        "tpr": det["tpr"], "fpr": det["fpr"]}}
        if "fig6_quaternion" in summary:
            q = summary["fig6_quaternion"]
            out["fig6_quaternion"] = {"angles_deg": q["angles_deg"], "success_rate": q["success_rate"],
                                      "trials_per_angle": q["trials_per_angle"]}
        print(dumps_json(out))
    else:
        print(comparison_markdown(summary))
        print(f"outputs in {args.out}/")
    return 0

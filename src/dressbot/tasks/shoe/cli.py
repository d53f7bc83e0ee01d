"""``dressbot shoe``: the personalised shoe-fitting assistant of seed 002.

Examples::

    dressbot shoe assist --text --user ana               # type commands ("begin", "take the blue shoe", ...)
    dressbot shoe assist --robot kinematic --text        # the kinematic WAM (no MuJoCo world)
    dressbot shoe assist --script session.txt --json     # reproducible scripted demo (see docs/shoe.md)
    dressbot shoe assist --voice --user ana              # speak into the microphone (needs sox 'rec')
    dressbot shoe assist --voice --audio talk.wav --robot kinematic   # a recorded stream, simulated time
    dressbot shoe study --profile quick --json           # the simulated 12-participant study
    dressbot shoe tlx                                    # raw NASA-TLX questionnaire for a real study
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dressbot.core.errors import InputError
from dressbot.tasks.remote import ROS, add_ros_master_argument, check_ros_arguments

if TYPE_CHECKING:
    from dressbot.tasks.shoe.session import AssistantSession

HELP_LINES = """first say: begin
commands: begin | calibrate pointing | take this shoe | take the {blue,red,green,yellow} shoe |
          dress me | move {forward,back,up,down} | stop | that's ok | abort
answers:  yes | no          (taking, bringing, moving and releasing are read back first)
user:     point COLOR | lower | extend | withdraw | wait SECONDS | wav FILE.wav | say TEXT
timed:    after SECONDS COMMAND   (heard SECONDS later, e.g. during a motion)
outside:  abort! | stop!          (as the viewer's button)      quit: q"""


def _assist(args: argparse.Namespace) -> int:
    from dressbot.experiments.filmstrip import record_scenes
    from dressbot.tasks.shoe.assist import make_session
    from dressbot.tasks.shoe.report import FILMSTRIP

    if args.audio and not args.voice:
        raise InputError("--audio: needs --voice (it replaces the microphone)")
    check_ros_arguments(args)
    quiet = args.json
    echo = None if quiet else (lambda text: print(f"robot: {text}"))
    live: list[Any] = []  # the session, once made (labels and clock of the pictures)
    with record_scenes(FILMSTRIP, label=lambda: live[0].state.value if live else "",
                       clock=lambda: live[0].clock_s if live else 0.0) as rec:
        return _assist_session(args, make_session, quiet, echo, live, rec)


def _assist_session(args: argparse.Namespace, make_session: Any, quiet: bool, echo: Any, live: list[Any],
                    rec: Any) -> int:
    from dressbot.tasks.shoe.assist import LineResult, ScriptRunner, status_text

    session, backend = make_session(args.user, args.store, echo,
                                    silent=args.silent or args.script is not None or quiet,
                                    rendered_shoes=args.render, robot=args.robot)
    live.append(session)
    if session.profile_message and not quiet:
        print(f"profile: {session.profile_message}")
    elif args.user and not quiet:
        p = session.profile
        print(f"profile of {args.user}: A={p.calibration.a:.3f} B={p.calibration.b_rad:.3f} rad, "
              f"d_xy={p.offset.d_xy_m:.3f} m, d_z={p.offset.d_z_m:.3f} m")
    runner = ScriptRunner(session, seed=args.seed, backend=backend)

    def show(r: LineResult) -> None:
        rec.capture()  # the user's moves pose the person without stepping the world
        if not quiet:
            heard = f" (heard: \"{r.heard}\")" if r.heard is not None else ""
            print(f"[{session.clock_s:7.1f} s] {r.line}{heard} -> {r.status}")

    if args.skip_confirmation_above is not None:
        _set_policy(args, session)
    session.greet()  # first contact: what to say first
    if not quiet:
        print(f"[{session.clock_s:7.1f} s] {status_text(session.fsm)}")
        if not args.script:
            print(HELP_LINES)
    if args.script:
        runner.run_script(args.script, on_line=show)
    elif args.voice:
        _listen(args, session, runner, quiet)
    else:
        while True:
            try:
                line = input("> ")
            except EOFError:
                break
            if line.strip().lower() in ("q", "quit", "exit"):
                break
            try:
                r = runner.run_line(line)
            except InputError as exc:
                print(f"error: {exc}", file=sys.stderr)
                continue
            if r is not None:
                show(r)
    written = _pictures(args, session, rec)
    world = backend.robot.sim.world if backend.robot.sim is not None else None  # None: --robot ros
    if args.frame and world is not None:
        from PIL import Image

        Image.fromarray(world.render_free(lookat=(0.7, -0.1, 0.5), distance_m=2.4, azimuth_deg=210.0,
                                          elevation_deg=-25.0)).save(args.frame)
    if args.json:
        p = session.profile
        print(json.dumps({
            "state": session.state.value, "clock_s": round(session.clock_s, 3),
            "delivered": sorted(set(session.config.scene.colors) - session.fsm.available - {session.fsm.holding}),
            "holding": session.fsm.holding,
            "awaiting_confirmation": session.fsm.pending is not None,
            "stop_latencies_s": [round(t, 4) for t in session.log.stop_latencies_s],
            "speech_to_halt_s": [round(t, 4) for t in session.log.speech_to_halt_s],
            "heard": heard_json(session),
            "profile": {"A": p.calibration.a, "B_rad": p.calibration.b_rad, "d_xy_m": p.offset.d_xy_m,
                        "d_z_m": p.offset.d_z_m, "calibrated": p.calibrated, "adjusted": p.adjusted},
            "events": session.log.events, "pictures": [str(p) for p in written],
        }))
    else:
        for p in written:
            print(f"wrote {p}")
    return 0


def _pictures(args: argparse.Namespace, session: Any, rec: Any) -> list[Path]:
    """The session's filmstrip PNG and animated GIF (MuJoCo backend only), under ``--out``."""
    from dressbot.experiments.filmstrip import write_trial_pictures

    if args.no_pictures or rec.world is None:
        return []
    rec.finish()
    delivered = sorted(set(session.config.scene.colors) - session.fsm.available - {session.fsm.holding})
    ending = f"state {session.state.value}; delivered {', '.join(delivered) or 'none'}"
    name = Path(args.script).stem if args.script else "interactive"
    film = write_trial_pictures(rec, Path(args.out), f"assist_{name}_{args.seed}",
                                f"shoe assist ({name}, seed {args.seed}); time = session clock", ending,
                                events=[(float(t), str(n), str(d)) for t, n, d in session.log.events])
    return [film.filmstrip, film.animation, film.extra["episode"]]


def _set_policy(args: argparse.Namespace, session: AssistantSession) -> None:
    """``--skip-confirmation-above``: store the user's read-back policy and use it in this session."""
    from dressbot.tasks.shoe.dialogue import ConfirmationPolicy, save_policy

    if not args.user or session.store is None:
        raise InputError("--skip-confirmation-above: needs --user (the policy is stored in the user's profile)")
    v = args.skip_confirmation_above
    policy = ConfirmationPolicy(None if v.lower() in ("never", "none") else _fraction(v))
    save_policy(session.store, args.user, policy)
    session.policy = policy
    if not args.json:
        t = policy.skip_above_confidence
        print(f"read-back policy of {args.user}: " +
              ("always read back" if t is None else f"skip above a recognition confidence of {t:g}"))


def _fraction(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"--skip-confirmation-above: expected a number from 0 to 1 or 'never', got {text!r}") from None


#: simulated time per step of the voice loop [s] (the skeleton tracker's period)
LISTEN_STEP_S = 0.1


def _listen(args: argparse.Namespace, session: AssistantSession, runner: Any, quiet: bool) -> None:
    """``--voice``: continuous listening (issue 15). The session polls the listener's command source at
    every step of this loop and once per control period of every motion, so "stop" halts a move.

    With ``--audio FILE.wav`` the file is the stream, played on the session clock (simulated time) until
    it ends; else the microphone, in real time (the session clock is paced to the wall clock), until
    Ctrl-C."""
    from dressbot.hri.audio import MicrophoneStream, load_wav
    from dressbot.hri.listener import Listener
    from dressbot.tasks.shoe.assist import status_text
    from dressbot.tasks.shoe.dialogue import LiveCommands, StreamCommands

    listener = Listener(runner.recognizer())
    mic = None
    source: StreamCommands | LiveCommands
    if args.audio:
        source = StreamCommands(listener, load_wav(args.audio).samples, start_s=session.clock_s)
    else:
        mic = MicrophoneStream()
        source = LiveCommands(listener, mic.read_block)
        if not quiet:
            print("listening (Ctrl-C to end)")
    session.commands = source
    shown = 0
    try:
        while not source.finished:
            runner.pass_time(LISTEN_STEP_S)
            for hc in source.heard[shown:]:
                if not quiet:
                    verdict = hc.command.tag if hc.command is not None else "rejected"
                    conf = f", confidence {hc.confidence:.2f}" if hc.confidence is not None else ""
                    print(f"[{hc.time_s:7.1f} s] heard \"{hc.heard}\" ({verdict}{conf}) -> {status_text(session.fsm)}")
            shown = len(source.heard)
    except KeyboardInterrupt:
        pass
    finally:
        if isinstance(source, LiveCommands):
            source.close()
        if mic is not None:
            err = mic.error()
            mic.close()
            if err:
                print(f"microphone: {err}", file=sys.stderr)


def heard_json(session: AssistantSession) -> list[dict[str, Any]]:
    """What a ``--voice`` session's listener heard (empty otherwise): time, text, tag, confidence."""
    heard = getattr(session.commands, "heard", [])
    return [{"time_s": round(h.time_s, 3), "text": h.heard, "tag": h.command.tag if h.command is not None else None,
             "confidence": None if h.confidence is None else round(h.confidence, 4),
             "speech_end_s": None if h.speech_end_s != h.speech_end_s else round(h.speech_end_s, 3)} for h in heard]


def _study(args: argparse.Namespace) -> int:
    from dressbot.tasks.shoe.study import comparison_markdown, run_study, summary_json

    check_ros_arguments(args)
    if args.robot == ROS:
        args.workers = 1  # one robot, one trial at a time

    if args.studies is not None:  # issue 16 item 6: the study as a distribution over study seeds
        import json

        from dressbot.tasks.shoe.study import distribution_markdown, run_studies

        res = run_studies(Path(args.out), args.studies, profile=args.profile, seed=args.seed,
                          held_out=args.held_out, progress=not args.no_progress, n_workers=args.workers,
                          robot=args.robot, shoe=args.shoe)
        print(json.dumps(res, default=float) if args.json else distribution_markdown(res))
        return 0

    summary = run_study(Path(args.out), profile=args.profile, seed=args.seed, progress=not args.no_progress,
                        n_workers=args.workers, robot=args.robot, shoe=args.shoe)
    if args.json:
        print(summary_json(summary))
    else:
        print(comparison_markdown(summary))
        print(f"wrote {args.out}/summary.json, trials.csv, comparison.md, fig9_corrections.png, fig10_time.png")
    return 0


def _tlx(args: argparse.Namespace) -> int:
    from dressbot.tasks.shoe.tlx import DIMENSIONS, score

    if args.answers:
        try:
            values = [float(v) for v in args.answers.split(",")]
        except ValueError:
            raise InputError(f"--answers: expected six comma-separated numbers, got {args.answers!r}") from None
    else:
        values = []
        print("Raw NASA-TLX: rate each dimension from 0 to 100 (steps of 5).")
        for _, question, lo, hi in DIMENSIONS:
            while True:
                raw = input(f"{question} [0 = {lo}, 100 = {hi}]: ").strip()
                try:
                    v = float(raw)
                except ValueError:
                    print("please type a number from 0 to 100")
                    continue
                if 0 <= v <= 100:
                    values.append(v)
                    break
                print("please type a number from 0 to 100")
    s = score(values)
    if args.save:
        from dressbot.core.io import write_atomic

        out = Path(args.save)
        try:
            old = out.read_text(encoding="utf-8") if out.exists() else ""
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{out}: cannot append to it ({exc})") from None
        header = "participant,condition," + ",".join(s.ratings) + ",workload\n"
        if old and not old.startswith(header):
            raise InputError(f"{out}: not a TLX score file (its first line is not {header.strip()!r})")
        row = f"{args.participant},{args.condition}," + ",".join(f"{v:g}" for v in s.ratings.values()) + \
            f",{s.workload:.2f}\n"
        write_atomic(out, (old or header) + ("" if not old or old.endswith("\n") else "\n") + row)
    if args.json:
        print(json.dumps({"ratings": s.ratings, "workload": s.workload}))
    else:
        for k, v in s.ratings.items():
            print(f"{k:12s} {v:5.1f}")
        print(f"{'workload':12s} {s.workload:5.1f}  (raw TLX: mean of the six)")
    return 0


def _robot_flag(p: argparse.ArgumentParser, help_text: str, default: str | None = "sim") -> None:
    p.add_argument("--robot", choices=("sim", "kinematic", "mujoco", ROS), default=default,
                   help=help_text + " ('mujoco' is an alias of 'sim'; ros: a WAM over ROS, real or `dressbot ros "
                                    "serve --robot wam`, docs/ros.md)")
    add_ros_master_argument(p)


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``shoe`` sub-commands."""
    sub = parser.add_subparsers(dest="shoe_command")
    p = sub.add_parser("assist", help="run the assistant against the simulated scene (text, voice or script)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--text", action="store_true", help="typed commands (default)")
    mode.add_argument("--voice", action="store_true",
                      help="continuous listening: spoken commands from the microphone (sox 'rec'), heard also "
                           "while the robot moves; Ctrl-C ends")
    p.add_argument("--audio", metavar="FILE.wav",
                   help="with --voice: listen to this recording instead of the microphone, played on the "
                        "session clock (simulated time) until it ends")
    p.add_argument("--user", help="user name: load and store the personal profile")
    p.add_argument("--store", help="profile database (default $DRESSBOT_PROFILES, $DRESSBOT_HOME or ~/.local/share)")
    p.add_argument("--script", help="run the lines of a session script (reproducible demo)")
    _robot_flag(p, "the WAM the session drives (default sim: the MuJoCo scene, IK, grasp, live HSV shoe "
                   "recognition on Kinect 1; kinematic: the same moves without arm dynamics or world)")
    p.add_argument("--sim", dest="robot", action="store_const", const="sim", help="alias of --robot sim")
    p.add_argument("--render", action="store_true",
                   help="with --robot kinematic: locate the shoes by HSV on a rendered Kinect 1 frame")
    p.add_argument("--frame", help="with --robot sim: save a rendered overview PNG at the end")
    p.add_argument("--skip-confirmation-above", metavar="CONFIDENCE",
                   help="store the user's read-back policy: skip the question for spoken commands recognised "
                        "with a confidence above this (0-1), or 'never' (the default: always ask); needs --user")
    p.add_argument("--silent", action="store_true", help="print the robot's phrases without playing them")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated skeleton noise")
    p.add_argument("--json", action="store_true", help="print the final state, profile and events as JSON")
    p.add_argument("--out", default="out/shoe", help="directory of the filmstrip PNG and GIF (default out/shoe)")
    p.add_argument("--no-pictures", action="store_true", help="write no filmstrip / GIF")
    p.set_defaults(func=_assist)
    p = sub.add_parser("study", help="simulated 12-participant user study of §IV (mixed ANOVA, plots)")
    p.add_argument("--profile", choices=("tiny", "quick", "full"), default="quick",
                   help="quick: 1 rendition per utterance, kinematic WAM (also each study of --studies); "
                        "full: 6 renditions, MuJoCo WAM")
    p.add_argument("--out", default="out/shoe", help="output directory (default out/shoe)")
    p.add_argument("--seed", type=int, default=2019)
    p.add_argument("--workers", type=int, default=None, help="processes (default: CPU count)")
    _robot_flag(p, "WAM backend of the trials (default: the profile's; sim: IK, joint moves, grasp in the MuJoCo "
                   "scene; kinematic: the same moves without arm dynamics)", default=None)
    p.add_argument("--studies", type=int, default=None,
                   help="run N development study seeds (--seed, --seed+1, ...) plus held-out seeds 1000+ and "
                        "report each effect as a median with 95 %% interval (writes distribution.md)")
    p.add_argument("--held-out", type=int, default=None, help="with --studies: held-out study seeds (default N)")
    p.add_argument("--shoe", choices=("geometric", "mujoco"), default=None,
                   help="how the foot goes into the shoe (default geometric: tasks.shoe.shoe_fit; mujoco, with "
                        "--robot sim: the shoe hangs from the gripper by its ribbon in MuJoCo, the foot is "
                        "pushed in there)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_study)
    p = sub.add_parser("tlx", help="raw NASA-TLX questionnaire and scoring (for real participants)")
    p.add_argument("--answers", help="six comma-separated ratings instead of asking")
    p.add_argument("--participant", default="", help="participant id for --save")
    p.add_argument("--condition", default="", help="condition label for --save")
    p.add_argument("--save", help="append the scores to this CSV file")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_tlx)

"""``dressbot view``: replay a recorded episode, or watch the live demo session, in the browser."""

from __future__ import annotations

import argparse
import logging
import sys
import threading
from typing import TYPE_CHECKING

from dressbot.core.errors import InputError

if TYPE_CHECKING:
    from dressbot.viewer.app import ViewerConfig


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``view`` arguments to ``parser``."""
    parser.add_argument("episode", nargs="?", help="episode file (*.episode.npz) to replay")
    parser.add_argument(
        "--demo", action="store_true", help="live mode: run the stand-in assistant session (with an abort button)"
    )
    parser.add_argument("--record", metavar="PATH", help="with --demo: also record the session to PATH")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="with --demo: stop after this much simulated time [s] (default: until Ctrl-C)",
    )
    parser.add_argument("--no-camera", action="store_true", help="with --demo: no rendered camera image")
    parser.add_argument("--host", default="127.0.0.1", help="interface to serve on (default: 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8080, help="port (default: 8080; 0 picks a free one)")
    parser.add_argument("--loop", action="store_true", help="replay: restart at the end")
    parser.add_argument("--play", action="store_true", help="replay: start playing at once")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C (or the end of ``--duration``)."""
    import dressbot.sim  # noqa: F401  (selects the offscreen GL backend before mujoco is first imported)
    from dressbot.viewer.app import ViewerConfig

    logging.getLogger("websockets").setLevel(logging.WARNING)
    config = ViewerConfig(host=args.host, port=args.port)
    if args.demo:
        return _run_demo(args, config)
    if not args.episode:
        raise InputError(
            "view: give an episode file, or --demo for the live demo session",
            hint="dressbot view --demo --record out/demo.episode.npz --duration 10",
        )
    from dressbot.experiments.episode import load_episode
    from dressbot.viewer.playback import EpisodePlayer

    episode = load_episode(args.episode)
    player = EpisodePlayer(episode, config=config, loop=args.loop)
    print(
        f"dressbot view: {args.episode} ({len(episode)} steps, "
        f"{episode.time_s[-1] - episode.time_s[0]:.1f} s) at {player.app.url}  (Ctrl-C to stop)",
        file=sys.stderr,
    )
    player.start()
    if args.play:
        player.play()
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        player.close()
    return 0


def _run_demo(args: argparse.Namespace, config: ViewerConfig) -> int:
    from dressbot.experiments.episode import EpisodeRecorder
    from dressbot.viewer.live import DemoSession, LiveViewer, run_demo

    session = DemoSession(camera=not args.no_camera)
    viewer = LiveViewer(
        session.model,
        segments=session.SEGMENTS,
        force_names=["left"],
        camera_names=session.camera_names,
        abort_target=session,
        config=config,
    )
    recorder = None
    if args.record:
        recorder = EpisodeRecorder(
            joint_names=session.joint_names,
            segments=session.SEGMENTS,
            force_names=["left"],
            camera_names=session.camera_names,
            model=session.model,
            meta={"task": "viewer demo session (stand-in, no garment physics)"},
        )
    print(f"dressbot view: live demo session at {viewer.url}  (Ctrl-C to stop)", file=sys.stderr)
    stop = threading.Event()
    try:
        run_demo(viewer, session, stop, duration_s=args.duration, recorder=recorder)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
        session.close()
        if recorder is not None and len(recorder):
            if session.stop_event is not None:
                recorder.event(session.time_s, "safety_stop", str(session.stop_event))
            print(f"dressbot view: recorded {len(recorder)} steps to {recorder.save(args.record)}", file=sys.stderr)
    print(f"session state at exit: {session.state}", file=sys.stderr)
    return 0

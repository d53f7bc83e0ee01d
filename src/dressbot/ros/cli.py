"""``dressbot ros``: the simulator served over ROS 1, and episodes as rosbags."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="ros_command")
    s = sub.add_parser("serve", help="serve the MuJoCo Baxter or WAM on the real robot's ROS topics",
                       description="Serve the MuJoCo world on the topics, message types and rates of the real "
                                   "robot, with simulated time on /clock (see docs/ros.md).")
    s.add_argument("--robot", choices=("baxter", "wam"), required=True)
    s.add_argument("--scenario", choices=("glove", "tshirt", "shoe", "jacket"), default=None,
                   help="a task scene (default: the empty scene)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--ros-master", default=None, help="master URI (default $ROS_MASTER_URI or http://127.0.0.1:11311)")
    s.add_argument("--start-master", action="store_true", help="start a master on 127.0.0.1 at that URI's port")
    s.add_argument("--camera-rate", type=float, default=10.0, help="image rate [Hz] (0: no images)")
    s.add_argument("--enabled", action="store_true", help="start Baxter enabled (the real one starts disabled)")
    s.add_argument("--real-time-factor", type=float, default=1.0)
    s.add_argument("--clock-offset", type=float, default=0.0, help="add this to the served clock [s]")
    s.set_defaults(func=_serve)

    e = sub.add_parser("env", help="print the shell exports that make the robots' message types importable "
                                   "(rostopic echo, rosbag play of their topics)")
    e.set_defaults(func=_env)

    b = sub.add_parser("bag", help="write a recorded episode (.episode.npz) as a rosbag")
    b.add_argument("episode", type=Path)
    b.add_argument("--out", type=Path, required=True)
    b.add_argument("--json", action="store_true", help="print the written topics as JSON")
    b.set_defaults(func=_bag)


def _serve(args: argparse.Namespace) -> int:
    from dressbot.core.errors import InputError
    from dressbot.ros.serve import ServeConfig, serve

    if args.camera_rate < 0 or not args.real_time_factor > 0:
        raise InputError("--camera-rate must be >= 0 and --real-time-factor > 0")
    config = ServeConfig(args.robot, args.scenario, args.seed, args.camera_rate, args.real_time_factor,
                         args.enabled, clock_offset_s=args.clock_offset)
    return serve(config, master_uri=args.ros_master, start_master=args.start_master)


def _env(args: argparse.Namespace) -> int:
    import os

    from dressbot.ros.messages import ensure_messages

    path = ensure_messages()
    print(f'export PYTHONPATH="{path}${{PYTHONPATH:+:$PYTHONPATH}}"')
    if not os.environ.get("ROS_IP") and not os.environ.get("ROS_HOSTNAME"):
        print("export ROS_IP=127.0.0.1")
    return 0


def _bag(args: argparse.Namespace) -> int:
    from dressbot.experiments.episode import load_episode
    from dressbot.ros.bag import write_episode_bag

    counts = write_episode_bag(load_episode(args.episode), args.out)
    if args.json:
        print(json.dumps({"bag": str(args.out), "messages": counts}, indent=2))
    else:
        for topic, n in counts.items():
            print(f"{topic}: {n} messages")
        print(f"wrote {args.out}")
    return 0

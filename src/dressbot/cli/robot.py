"""``dressbot robot fk|info``: forward kinematics and joint tables of the robot models."""

from __future__ import annotations

import argparse
import json

from dressbot.core.errors import InputError
from dressbot.robots import robot_names


def _parse_q(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError(f"--q: expected comma-separated numbers in radians, got {text!r}") from None


def _fk(args: argparse.Namespace) -> int:
    from dressbot.robots.kinematics import hand_pose

    pose = hand_pose(args.robot, _parse_q(args.q), arm=args.arm)
    if args.json:
        print(json.dumps(pose))
    else:
        p, q = pose["position"], pose["quaternion_wxyz"]
        print(f"position [m]      : {p[0]:+.6f} {p[1]:+.6f} {p[2]:+.6f}")
        print(f"quaternion (wxyz) : {q[0]:+.6f} {q[1]:+.6f} {q[2]:+.6f} {q[3]:+.6f}")
    return 0


def _info(args: argparse.Namespace) -> int:
    from dressbot.robots.kinematics import joint_table

    rows = joint_table(args.robot)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'arm':<6} {'joint':<10} {'lower [rad]':>12} {'upper [rad]':>12} {'vel [rad/s]':>12} {'effort [Nm]':>12}")
    for r in rows:
        print(f"{r['arm']:<6} {r['joint']:<10} {r['lower_rad']:>12.5f} {r['upper_rad']:>12.5f} "
              f"{r['velocity_rad_s']:>12.2f} {r['effort_nm']:>12.1f}")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="robot_command", required=True)
    fk = sub.add_parser("fk", help="pose of the hand frame (Baxter <arm>_hand in base; WAM toolplate)")
    fk.add_argument("robot", choices=robot_names())
    fk.add_argument("--arm", choices=["left", "right"], default=None, help="Baxter arm")
    fk.add_argument("--q", required=True, help="joint vector q1,...,q7 [rad]")
    fk.add_argument("--json", action="store_true", help="print JSON")
    fk.set_defaults(func=_fk)
    info = sub.add_parser("info", help="joints and limits")
    info.add_argument("robot", choices=robot_names())
    info.add_argument("--json", action="store_true")
    info.set_defaults(func=_info)

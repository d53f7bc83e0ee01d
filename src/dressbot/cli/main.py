"""``dressbot`` entry point.

Sub-commands live in the package they belong to and are imported only when used, so ``dressbot
robot fk`` does not load the speech recogniser. Each module named in :data:`COMMANDS` defines
``register(parser)``, which adds its arguments (or its own sub-commands) and sets ``func`` to a
callable ``func(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import re
import sys
from collections.abc import Sequence
from typing import Any

from dressbot import __version__
from dressbot.core.errors import DressbotError

#: command -> (module defining ``register``, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "reproduce": ("dressbot.experiments.cli", "run every system's experiments and write out/report/index.html"),
    "demo": ("dressbot.cli.demo", "world demo: both Baxter arms track a Cartesian path (frame + plot in out/)"),
    "robot": ("dressbot.cli.robot", "robot models: forward kinematics and joint tables"),
    "glove": ("dressbot.tasks.glove.cli", "bi-manual glove dressing (seed 000): run one trial, bench"),
    "tshirt": ("dressbot.tasks.tshirt.cli", "DMP T-shirt dressing (seed 001): teach, learn, run, bench"),
    "shoe": ("dressbot.tasks.shoe.cli", "personalised shoe-fitting assistant (seed 002): assist, study"),
    "hri": ("dressbot.hri.cli", "speech recognition and spoken feedback"),
    "jacket": ("dressbot.tasks.jacket.cli", "personalised jacket dressing (seed 003): run, bench"),
    "usermodel": ("dressbot.usermodel.cli", "movement-space user models (Figueiredo-Jain GMM)"),
    "view": ("dressbot.viewer.cli", "watch a recorded or live trial in the browser"),
    "garments": ("dressbot.cli.garments", "flex cloth: calibrate the reduced-order garment constants"),
    "ros": ("dressbot.ros.cli", "ROS 1: serve the simulated Baxter/WAM on the real topics, episodes as rosbags"),
}


def _top_parser() -> argparse.ArgumentParser:
    epilog = "commands:\n" + "\n".join(f"  {name:<10} {text}" for name, (_, text) in COMMANDS.items())
    parser = argparse.ArgumentParser(
        prog="dressbot",
        description="Robot-assisted dressing toolkit and MuJoCo testbed.",
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"dressbot {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    return parser


#: a value that starts with a minus sign but is a number or a comma-separated list of numbers
_NEGATIVE_VALUES = re.compile(r"^-\d*\.?\d+(e[-+]?\d+)?(,\s*-?\d*\.?\d+(e[-+]?\d+)?)*$", re.IGNORECASE)


def join_negative_values(args: Sequence[str]) -> list[str]:
    """``["--q", "-0.5,0.2"]`` -> ``["--q=-0.5,0.2"]``: argparse takes a leading minus for an option, so a
    joint vector starting with a negative value would otherwise be refused ("expected one argument")."""
    out: list[str] = []
    i = 0
    while i < len(args):
        a = args[i]
        if a.startswith("--") and "=" not in a and i + 1 < len(args) and _NEGATIVE_VALUES.match(args[i + 1]):
            out.append(f"{a}={args[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _ros_connector(request: Any, master_uri: str) -> Any:
    """``--robot ros`` of the task commands (tasks do not import ``dressbot.ros``, which sits above them)."""
    from dressbot.ros.tasks import connect_task

    return connect_task(request, master_uri)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``dressbot`` command; returns the process exit code."""
    args_in = join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = _top_parser()
    command = next((a for a in args_in if not a.startswith("-")), None)
    if command is None or command not in COMMANDS:
        if command is not None:
            parser.error(f"unknown command {command!r}; choose from {', '.join(COMMANDS)}")
        parser.parse_args(args_in)  # handles --help / --version
        parser.print_help()
        return 2
    module_name, help_text = COMMANDS[command]
    sub = parser.add_subparsers(dest="command")
    sub_parser = sub.add_parser(command, help=help_text, description=help_text)
    try:
        module = importlib.import_module(module_name)
    except DressbotError as exc:  # e.g. no usable rendering backend
        print(f"dressbot {command}: error: {exc}", file=sys.stderr)
        if exc.hint:
            print(f"hint: {exc.hint}", file=sys.stderr)
        return 1
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.startswith("dressbot"):
            print(f"dressbot: the '{command}' command is not available in this build ({exc.name})", file=sys.stderr)
            return 2
        print(f"dressbot: '{command}' needs the Python package '{exc.name}': run scripts/setup.sh", file=sys.stderr)
        return 2
    module.register(sub_parser)
    args = parser.parse_args(args_in)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s"
    )
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    func = getattr(args, "func", None)
    if func is None:
        sub_parser.print_help()
        return 2
    if getattr(args, "robot", None) == "ros":  # --robot ros of a task command: the ROS transport
        from dressbot.tasks.remote import install_connector

        install_connector(_ros_connector)
    try:
        return int(func(args) or 0)
    except DressbotError as exc:
        print(f"dressbot {command}: error: {exc}", file=sys.stderr)
        if exc.hint:
            print(f"hint: {exc.hint}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("dressbot: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

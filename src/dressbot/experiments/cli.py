"""``dressbot reproduce``: run every system's experiments and write ``out/report/index.html``."""

from __future__ import annotations

import argparse
import json
import sys

from dressbot.experiments.report_types import Profile
from dressbot.experiments.reproduce import PROFILES, SYSTEMS, exit_code, reproduce


def register(parser: argparse.ArgumentParser) -> None:
    """Add the ``reproduce`` arguments to ``parser``."""
    parser.add_argument(
        "--profile",
        choices=PROFILES,
        default="quick",
        help="tiny (seconds, for tests), quick (default, minutes), full (the papers' trial counts)",
    )
    parser.add_argument("--full", action="store_true", help="same as --profile full")
    parser.add_argument(
        "--only",
        default="",
        metavar="SYSTEMS",
        help=f"comma-separated subset of {','.join(SYSTEMS)} (default: all)",
    )
    parser.add_argument("--out", default="out/report", help="report directory (default: out/report)")
    parser.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="trial backend: local process pool (default) or Ray",
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray cluster address to join (default with --backend ray: start a local Ray runtime)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=0,
        help="sections run at the same time, each in its own process (default 0: all; 1: one after the other)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--json", action="store_true", help="print summary.json to stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the report; prints the summary table (stderr with ``--json``, else stdout)."""
    from dressbot.experiments.report import format_summary_table

    profile: Profile = "full" if args.full else args.profile
    only = [s.strip() for s in args.only.split(",") if s.strip()] or None
    if args.address and args.backend != "ray":
        args.backend = "ray"
    outcomes, paths = reproduce(
        profile=profile,
        out_dir=args.out,
        only=only,
        progress=not args.no_progress,
        backend=args.backend,
        address=args.address,
        jobs=args.jobs or None,
    )
    summary = json.loads(paths["json"].read_text(encoding="utf-8"))
    table_out = sys.stderr if args.json else sys.stdout
    print(format_summary_table(summary), file=table_out)
    print(f"report: {paths['html']}  (numbers: {paths['json']})", file=table_out)
    if args.json:
        print(json.dumps(summary, indent=2))
    return exit_code(outcomes)

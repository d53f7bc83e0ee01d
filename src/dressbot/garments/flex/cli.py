"""``dressbot garments calibrate``: fit reduced-order garment constants to flex-cloth experiments."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from dressbot.core.errors import InputError
from dressbot.core.io import dumps_json, write_json

#: garments with a flex reference model, and the ones still to come
FLEX_GARMENTS = ("glove",)
PLANNED = ("tshirt", "jacket")


def register(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True)
    c = sub.add_parser("calibrate", help="fit the opening compliance of the reduced-order glove to flex cloth")
    c.add_argument("--garment", default="glove", help=f"one of {', '.join(FLEX_GARMENTS)}")
    c.add_argument("--tilts", default="0,15,30", help="opening tilts to search at [deg], comma-separated")
    c.add_argument("--iterations", type=int, default=5, help="bisection steps per tilt (bracket halves each step)")
    c.add_argument("--out", type=Path, default=Path("out/garments/glove_flex_parameters.json"),
                   help="versioned parameter file to write")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.set_defaults(func=_calibrate)


def _calibrate(args: argparse.Namespace) -> int:
    from dressbot.garments.flex.calibrate import calibrate_glove

    if args.garment not in FLEX_GARMENTS:
        later = f" ({', '.join(PLANNED)} have no flex model yet)" if args.garment in PLANNED else ""
        raise InputError(f"--garment: {args.garment!r} is not one of {', '.join(FLEX_GARMENTS)}{later}")
    try:
        tilts = tuple(float(t) for t in args.tilts.split(","))
    except ValueError:
        raise InputError(f"--tilts: expected comma-separated angles in degrees, got {args.tilts!r}") from None
    if not 1 <= args.iterations <= 12:
        raise InputError(f"--iterations: expected 1-12, got {args.iterations}")
    result = asdict(calibrate_glove(tilts_deg=tilts, iterations=args.iterations))
    write_json(args.out, result)
    if args.json:
        print(dumps_json(result))
    else:
        print(f"glove finger opening compliance c = {1000 * result['opening_compliance_m']:.2f} mm "
              f"(fit residual {1000 * result['residual_m']:.2f} mm; flex runs that diverged: {result['diverged']})")
        print(f"fabric-on-finger friction mu = {result['friction_coefficient']:.3f} "
              f"(spread over the loads {result['friction_residual']:.3f})")
        for s in result["searches"]:
            print(f"  tilt {s['tilt_deg']:4.1f} deg: entry stops at {1000 * s['threshold_m']:.2f} "
                  f"+- {1000 * s['residual_m']:.2f} mm off axis")
        print(f"wrote {args.out}")
    return 0

"""``dressbot garments calibrate|compare``: fit reduced-order garment constants to flex-cloth experiments,
and measure how often the reduced-order rules agree with the cloth."""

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
    k = sub.add_parser("compare", help="reduced-order vs flex outcomes of openings pulled over a fingertip")
    k.add_argument("--garment", default="glove", help=f"one of {', '.join(FLEX_GARMENTS)}")
    k.add_argument("--n", type=int, default=200, help="sampled configurations")
    k.add_argument("--seed", type=int, default=0)
    k.add_argument("--json", action="store_true", help="print the result as JSON")
    k.set_defaults(func=_compare)


def _check_garment(name: str) -> None:
    if name not in FLEX_GARMENTS:
        later = f" ({', '.join(PLANNED)} have no flex model yet)" if name in PLANNED else ""
        raise InputError(f"--garment: {name!r} is not one of {', '.join(FLEX_GARMENTS)}{later}")


def _compare(args: argparse.Namespace) -> int:
    from dressbot.garments.flex.compare import compare_glove_entry
    from dressbot.garments.glove import GloveModel
    from dressbot.tasks.glove.scenario import FREE_OFFSET_SIGMA_M, TILT_MAX_DEG

    _check_garment(args.garment)
    if args.n < 1:
        raise InputError(f"--n: expected >= 1, got {args.n}")
    # seed 000's initial-state distribution: free glove-finger offsets N(0, 12 mm), tilt U(0, 25 deg)
    cmp = compare_glove_entry(args.n, args.seed, FREE_OFFSET_SIGMA_M, TILT_MAX_DEG, GloveModel.ENTRY_TILT_RAD,
                              progress=not args.json)
    result = {"garment": args.garment, "n": args.n, "seed": args.seed, "agreement": round(cmp.agreement, 4),
              "matrix_reduced_order_by_flex": cmp.matrix(), "disagreements": cmp.disagreements(),
              "samples": cmp.samples}
    if args.json:
        print(dumps_json(result))
        return 0
    print(f"opening over a fingertip, {args.n} samples (seed {args.seed}): outcome agreement "
          f"{100 * cmp.agreement:.1f} %")
    print("reduced-order \\ flex   " + "  ".join(f"{o:>9}" for o in ("entered", "caught", "slid_off", "diverged")))
    for r, row in cmp.matrix().items():
        print(f"{r:>20}   " + "  ".join(f"{row[o]:>9}" for o in ("entered", "caught", "slid_off", "diverged")))
    for kind, d in cmp.disagreements().items():
        print(f"  {kind}: {d['n']} (mean offset {d['lateral_mm']} mm, tilt {d['tilt_deg']} deg)")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from dressbot.garments.flex.calibrate import calibrate_glove

    _check_garment(args.garment)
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

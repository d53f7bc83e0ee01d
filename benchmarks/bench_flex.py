"""Speed of the flex cloth reference: real-time factor of one finger pull against the mesh size, beside the
reduced-order glove's pulling update (the reference, measured in the same run).

Run on demand: ``.venv/bin/python benchmarks/bench_flex.py``. Target (issue 13): one flex finger pull
>= 1x real time on one core.
"""

from __future__ import annotations

from bench_glove import reference_step_s  # benchmarks/ is the script's directory
from dressbot.garments.flex.tube import FingerSpec, FlexMaterial, FlexTube, pull_onto_tip

MESHES = ((12, 4), (16, 8), (24, 12), (32, 16))
CONTROL_PERIOD_S = 0.02  # the glove task's 50 Hz


def reduced_order_rtf() -> float:
    """Real-time factor of the reduced-order glove's pulling update at the glove's control rate (the
    reference of ``bench_glove.py``: one pure pulling update of the glove mechanics)."""
    return CONTROL_PERIOD_S / reference_step_s()


def main() -> None:
    ref = reduced_order_rtf()
    print(f"reduced-order glove pulling update: {ref:,.0f}x real time (reference)")
    print("| vertices | mesh (around x along) | outcome | flex pull x real time | reduced-order / flex |")
    print("|---|---|---|---|---|")
    for around, along in MESHES:
        tube = FlexTube(radius_m=0.010775, length_m=0.05, n_around=around, n_along=along)
        run = pull_onto_tip(tube, FlexMaterial(), FingerSpec(), lateral_m=0.004)
        rtf = run.real_time_factor
        print(f"| {tube.n_vertices} | {around} x {along} | {run.outcome} | {rtf:.2f} | {ref / rtf:,.0f} |")


if __name__ == "__main__":
    main()

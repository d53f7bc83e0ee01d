"""Speed of the flex cloth reference: real-time factor of one finger pull against the mesh size, beside the
reduced-order glove's pulling update (the reference, measured in the same run).

Run on demand: ``.venv/bin/python benchmarks/bench_flex.py``. Target (issue 13): one flex finger pull
>= 1x real time on one core.
"""

from __future__ import annotations

import time

import numpy as np

from dressbot.garments.flex.tube import FingerSpec, FlexMaterial, FlexTube, pull_onto_tip
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_table1

MESHES = ((12, 4), (16, 8), (24, 12), (32, 16))
CONTROL_PERIOD_S = 0.02  # the glove task's 50 Hz


def reduced_order_rtf(n: int = 2000) -> float:
    """Real-time factor of the reduced-order glove's pulling update at the glove's control rate."""
    hand = make_hand()
    m = sample_table1(hand, 0).model(hand)
    ax, x = hand.root.axis, hand.R[:, 0]
    g0 = m.wrist_opening()
    t = time.perf_counter()
    for k in range(n):
        p = g0 + 1e-5 * k * ax
        m.pull(np.stack([p + 0.03 * x, p - 0.03 * x]))
    return n * CONTROL_PERIOD_S / (time.perf_counter() - t)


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

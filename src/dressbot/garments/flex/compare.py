"""Agreement of the reduced-order opening-over-tip rule with flex cloth, over sampled configurations.

Each sample is an opening pulled over a fingertip from a lateral offset and a tilt; the reduced-order
prediction and the flex run each give one of *entered*, *caught*, *slid_off*, and the comparison is a
confusion matrix. The reduced-order prediction is ``garments.tube.ring_enters_tip`` for *entered*; an
opening that does not enter is *caught* when its rim meets the fingertip (a ring of radius ``r`` whose
centre is within ``r + rho`` of the axis) and *slid_off* otherwise — the rigid-ring geometry the glove
model uses when an opening stays at a tip.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from dressbot.core.geometry import BodyCapsule
from dressbot.core.rng import substream
from dressbot.garments.flex.tube import FingerSpec, FlexMaterial, FlexTube, Outcome, pull_onto_tip
from dressbot.garments.tube import ring_enters_tip

OUTCOMES: tuple[Outcome, ...] = ("entered", "caught", "slid_off", "diverged")


def reduced_order_outcome(lateral_m: float, tilt_rad: float, ring_radius_m: float, finger: FingerSpec,
                          max_tilt_rad: float) -> Outcome:
    """The reduced-order rule's outcome for an opening of (inner) radius ``ring_radius_m`` centred
    ``lateral_m`` off the finger axis at the tip, its plane tilted ``tilt_rad`` about the grasp line."""
    cap = BodyCapsule("finger", (0.0, 0.0, -finger.length_m), (0.0, 0.0, 0.0), finger.radius_m)
    centre = np.array([0.0, lateral_m, 0.0])
    normal = np.array([0.0, -math.sin(tilt_rad), math.cos(tilt_rad)])
    if ring_enters_tip(centre, normal, ring_radius_m, cap, max_tilt_rad):
        return "entered"
    return "caught" if abs(lateral_m) < ring_radius_m + finger.radius_m else "slid_off"


@dataclass
class Comparison:
    """Outcomes of the two models on the same samples."""

    samples: list[dict[str, float | str]] = field(default_factory=list)

    def matrix(self) -> dict[str, dict[str, int]]:
        """``matrix[reduced_order][flex]`` counts."""
        c = Counter((str(s["reduced_order"]), str(s["flex"])) for s in self.samples)
        return {r: {f: c[(r, f)] for f in OUTCOMES} for r in OUTCOMES[:3]}

    @property
    def agreement(self) -> float:
        n = len(self.samples)
        return sum(1 for s in self.samples if s["reduced_order"] == s["flex"]) / n if n else float("nan")

    def disagreements(self) -> dict[str, dict[str, float]]:
        """Per kind of disagreement (``"<reduced>-><flex>"``): count and mean offset [mm] and tilt [deg]."""
        out: dict[str, dict[str, float]] = {}
        for s in self.samples:
            if s["reduced_order"] == s["flex"]:
                continue
            k = f"{s['reduced_order']}->{s['flex']}"
            d = out.setdefault(k, {"n": 0, "lateral_mm": 0.0, "tilt_deg": 0.0})
            d["n"] += 1
            d["lateral_mm"] += 1000.0 * float(s["lateral_m"])
            d["tilt_deg"] += float(s["tilt_deg"])
        for d in out.values():
            d["lateral_mm"] = round(d["lateral_mm"] / d["n"], 2)
            d["tilt_deg"] = round(d["tilt_deg"] / d["n"], 1)
        return out


def compare_glove_entry(n: int, seed: int, lateral_sigma_m: float, tilt_max_deg: float, max_tilt_rad: float,
                        tube: FlexTube | None = None, material: FlexMaterial | None = None,
                        finger: FingerSpec | None = None, progress: bool = False) -> Comparison:
    """Sample ``n`` entries (offset ``|N(0, lateral_sigma_m)|``, tilt ``U(0, tilt_max_deg)``; seed ``seed``)
    and classify each with both models. The flex tube's inner radius is the reduced-order ring radius."""
    material = material or FlexMaterial()
    finger = finger or FingerSpec()
    tube = tube or FlexTube(radius_m=1.05 * finger.radius_m + 0.5 * material.thickness_m)
    inner = tube.radius_m - 0.5 * material.thickness_m
    rng = substream(seed, "flex.compare.glove_entry")
    out = Comparison()
    for _ in tqdm(range(n), desc="flex entries", unit="run", disable=not progress):
        lateral = abs(float(rng.normal(0.0, lateral_sigma_m)))
        tilt = math.radians(float(rng.uniform(0.0, tilt_max_deg)))
        ro = reduced_order_outcome(lateral, tilt, inner, finger, max_tilt_rad)
        run = pull_onto_tip(tube, material, finger, lateral_m=lateral, tilt_rad=tilt)
        out.samples.append({"lateral_m": round(lateral, 6), "tilt_deg": round(math.degrees(tilt), 2),
                            "reduced_order": ro, "flex": run.outcome, "flex_force_p95_n": round(run.force_p95_n, 4)})
    return out


__all__ = ["Comparison", "OUTCOMES", "compare_glove_entry", "reduced_order_outcome"]

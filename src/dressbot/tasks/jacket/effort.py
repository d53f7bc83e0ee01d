"""The simulated user's effort of holding an arm pose: joint-range proximity and torque against gravity.

Seed 003 names reaching "with" and "without difficulty" (§III-B) but measures no difficulty; the
simulated user of the jacket trials gets this model so that a placement's difficulty is a number
(docs/jacket.md, "Effort"). For one arm at joint vector ``q``:

- **range proximity** ``rho = max_j u_j``, the largest fraction of its range a joint of that arm uses
  (:func:`~dressbot.tasks.jacket.motions.range_use`: 0 at the neutral pose, 1 at a limit);
- **gravity torque** ``g_rel = |sum_i m_i r_i,h| / sum_i m_i l_i``: the shoulder torque of the arm's
  weight (upper arm, forearm, hand; masses and centres of mass from Winter 2009, Table 4.1, as
  fractions of body mass, which cancels) relative to the same arm held straight out horizontally;
- **effort** ``E = w_range rho + w_gravity g_rel`` (weights: our choice, 0.5 each, fixed 2026-12-22
  before any trial was run with them);
- **range margin**: the smallest distance of a joint of that arm to either of its limits [deg].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_choice
from dressbot.humans import UpperBody
from dressbot.tasks.jacket.motions import range_use

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class EffortParams:
    """Parameters of :func:`arm_effort`.

    Attributes:
        range_weight, gravity_weight: weights of the two terms (our choice, 0.5 each).
        mass_fractions: upper arm, forearm, hand mass as fractions of body mass (Winter 2009, Table
            4.1: 0.028, 0.016, 0.006).
        com_fractions: their centres of mass from the proximal end, as fractions of segment length
            (Winter 2009, Table 4.1: 0.436, 0.430, 0.506).
    """

    range_weight: float = 0.5
    gravity_weight: float = 0.5
    mass_fractions: tuple[float, float, float] = (0.028, 0.016, 0.006)
    com_fractions: tuple[float, float, float] = (0.436, 0.430, 0.506)


class Effort(NamedTuple):
    """Effort of holding one arm pose (see the module docstring); all terms dimensionless but the margin."""

    effort: float
    range_proximity: float
    gravity_torque: float
    range_margin_deg: float


def arm_effort(body: UpperBody, q: ArrayLike, side: str = "right", params: EffortParams | None = None) -> Effort:
    """Effort of ``body`` holding arm ``side`` at joint vector ``q`` (n_joints,) [rad]."""
    p = params or EffortParams()
    check_choice(side, "side", ("left", "right"))
    qv = np.asarray(q, dtype=float)
    cols = [i for i, n in enumerate(body.joint_names) if n.startswith(f"{side}_")]
    rho = float(np.max(range_use(body, qv)[cols]))
    lo, hi = body.joint_ranges()[cols].T
    margin = float(np.degrees(np.min(np.minimum(qv[cols] - lo, hi - qv[cols]))))
    pts = body.points(qv)
    sh, el, wr, tip = (pts[f"{side}_{k}"] for k in ("shoulder", "elbow", "wrist", "fingertip"))
    segs = ((sh, el), (el, wr), (wr, tip))
    moment = np.zeros(2)  # sum_i m_i r_i, horizontal part [fractions of body mass x m]
    straight = 0.0  # the same with the arm straight and horizontal
    reach = 0.0
    for (a, b), m, c in zip(segs, p.mass_fractions, p.com_fractions, strict=True):
        r = a + c * (b - a) - sh
        moment += m * r[:2]
        length = float(np.linalg.norm(b - a))
        straight += m * (reach + c * length)
        reach += length
    g_rel = float(np.linalg.norm(moment) / straight) if straight > 0 else math.nan
    return Effort(p.range_weight * rho + p.gravity_weight * g_rel, rho, g_rel, margin)

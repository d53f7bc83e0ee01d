"""Jacket results as distributions over simulated studies (issue 16): per-study values, then the median
and the central 95 % interval over studies.

One study is one draw of simulated users (a new user per limitation level, see
:class:`~dressbot.tasks.jacket.bench.TrialProtocol`). Per study and mode: the success rate, the median
effort of the step-2 reach and the median reach margins (:mod:`~dressbot.tasks.jacket.effort`); per
study, the effects personalised - naive. Over studies: median and the 2.5 / 97.5 percentiles (linear
interpolation; with 10 studies that interval is nearly the range).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: per-trial metrics summarised per study (median over the study's trials that reached step 2)
TRIAL_METRICS: tuple[str, ...] = ("effort", "effort_range", "effort_gravity", "reach_range_margin_deg",
                                  "reach_clearance_margin_m", "offset_m")


def distribution(values: Sequence[float]) -> dict[str, Any]:
    """Median and central 95 % interval of per-study values (NaN values dropped)."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"median": None, "ci95": None, "studies": 0}
    lo, med, hi = np.percentile(v, [2.5, 50.0, 97.5])
    return {"median": float(med), "ci95": [float(lo), float(hi)], "studies": int(v.size)}


def per_study(records: Sequence[dict[str, Any]]) -> dict[int, dict[str, dict[str, float]]]:
    """study -> mode -> {success_rate, trials, median of each of ``TRIAL_METRICS``}."""
    out: dict[int, dict[str, dict[str, float]]] = {}
    for study in sorted({int(r["params"]["study"]) for r in records}):
        rs = [r for r in records if int(r["params"]["study"]) == study]
        out[study] = {}
        for mode in sorted({r["method"] for r in rs}):
            m = [r for r in rs if r["method"] == mode]
            row: dict[str, float] = {"success_rate": float(np.mean([bool(r["success"]) for r in m])),
                                     "trials": float(len(m))}
            for key in TRIAL_METRICS:
                vals = [r["metrics"][key] for r in m if r["metrics"].get(key) is not None]
                row[key] = float(np.median(vals)) if vals else math.nan
            out[study][mode] = row
    return out


def study_summary(records: Sequence[dict[str, Any]], effect: tuple[str, str] = ("personalised", "naive")
                  ) -> dict[str, Any]:
    """Distribution over studies of every per-study value, per mode, and of the effects ``a - b``."""
    ps = per_study(records)
    modes = sorted({m for s in ps.values() for m in s})
    keys = ("success_rate", *TRIAL_METRICS)
    out: dict[str, Any] = {"studies": len(ps), "by_mode": {}, "effects": {}}
    for mode in modes:
        out["by_mode"][mode] = {k: distribution([s[mode][k] for s in ps.values() if mode in s]) for k in keys}
    a, b = effect
    both = [s for s in ps.values() if a in s and b in s]
    if both:
        out["effects"][f"{a} - {b}"] = {k: distribution([s[a][k] - s[b][k] for s in both]) for k in keys}
    return out


def fmt(d: dict[str, Any], scale: float = 1.0, digits: int = 2) -> str:
    """``median [lo, hi]`` of a :func:`distribution` (times ``scale``), or ``-``."""
    if d.get("median") is None:
        return "-"
    lo, hi = d["ci95"]
    return f"{scale * d['median']:.{digits}f} [{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"

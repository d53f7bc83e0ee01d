"""Jacket results as distributions over simulated studies (issue 16): per-study values, then the median
and the central 95 % interval over studies.

One study is one draw of simulated users (a new user per limitation level, see
:class:`~dressbot.tasks.jacket.bench.TrialProtocol`). Per study and mode: the success rate, the median
effort of the step-2 reach and the median reach margins (:mod:`~dressbot.tasks.jacket.effort`); per
study, the effects personalised - naive. Over studies: median and the 2.5 / 97.5 percentiles
(:mod:`dressbot.experiments.over_studies`, shared with the shoe study).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from dressbot.experiments.over_studies import distribution, paired_differences

#: per-trial metrics summarised per study (median over the study's trials that reached step 2)
TRIAL_METRICS: tuple[str, ...] = ("effort", "effort_range", "effort_gravity", "reach_range_margin_deg",
                                  "reach_clearance_margin_m", "offset_m")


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
    if any(a in s and b in s for s in ps.values()):
        out["effects"][f"{a} - {b}"] = paired_differences(list(ps.values()), a, b, keys)
    return out


__all__ = ["TRIAL_METRICS", "per_study", "study_summary"]

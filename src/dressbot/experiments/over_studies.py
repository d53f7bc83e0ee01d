"""Results as distributions over simulated studies (issue 16 item 6), shared by the task experiments.

A simulated study (e.g. seed 002's 12 participants, or a set of jacket users) is one draw of simulated
people. Run for several study seeds, each effect has one value per study; this module gives its median
and central 95 % interval over studies (the 2.5th and 97.5th percentiles, numpy's linear interpolation;
with 10 studies the interval is nearly the range, with 3 it is the range), and formats it.

Undefined per-study values (None, NaN, inf: e.g. a reduction relative to zero corrections) are left out
and the number of studies that had a value is reported as ``n``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

#: percentiles of the reported interval
INTERVAL_PERCENTILES: tuple[float, float] = (2.5, 97.5)


def distribution(values: Sequence[float | None]) -> dict[str, Any]:
    """Median and central 95 % interval of the defined per-study values.

    Returns:
        ``{"median": m, "ci95": [lo, hi], "n": k}`` (``median`` and ``ci95`` None when no value is defined).
    """
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"median": None, "ci95": None, "n": 0}
    lo, hi = np.percentile(v, INTERVAL_PERCENTILES)
    return {"median": float(np.median(v)), "ci95": [float(lo), float(hi)], "n": int(v.size)}


def distributions(per_study: Sequence[Mapping[str, float | None]]) -> dict[str, dict[str, Any]]:
    """:func:`distribution` of every key over the studies (a key missing from a study counts as undefined)."""
    keys: list[str] = []
    for s in per_study:
        keys += [k for k in s if k not in keys]
    return {k: distribution([s.get(k) for s in per_study]) for k in keys}


def paired_differences(per_study: Sequence[Mapping[str, Mapping[str, float]]], a: str, b: str,
                       keys: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Distribution over studies of the within-study differences ``a - b`` (e.g. personalised - naive) of
    each key, over the studies that have both conditions."""
    both = [s for s in per_study if a in s and b in s]
    return {k: distribution([s[a][k] - s[b][k] for s in both]) for k in keys}


def fmt(d: Mapping[str, Any] | None, scale: float = 1.0, digits: int = 2, suffix: str = "",
        show_n: bool = False) -> str:
    """``median [lo, hi]`` of a :func:`distribution` (times ``scale``, ``digits`` decimals, each number
    followed by ``suffix``, optionally `` (n=k)``), or ``-`` when undefined."""
    if not d or d.get("median") is None:
        return "-"
    lo, hi = d["ci95"]

    def f(x: float) -> str:
        return f"{scale * x:.{digits}f}{suffix}"

    return f"{f(d['median'])} [{f(lo)}, {f(hi)}]" + (f" (n={d['n']})" if show_n else "")


__all__ = ["INTERVAL_PERCENTILES", "distribution", "distributions", "fmt", "paired_differences"]

"""Reaching regions of a joint's movement space (seed 003, §III-B) and the step-2 offset (eqs. (3)-(4)).

The flexibility weight of component k of joint m is its mixing probability pi_k^m.  Component k is a
*reaching-without-difficulty* region when ``pi_k >= 1 / K`` and a *reaching-with-difficulty* region
otherwise.  (The paper's text gives the label "reaching-without-difficulty" to both cases; the second is
clearly meant to be "with difficulty", which is what §III-C uses for the rehabilitation mode.)
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_vector
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]

__all__ = ["Region", "RegionChoice", "choose_component", "component_regions", "region_volume_m3"]


class Region(StrEnum):
    """Reaching capability of one mixture component."""

    WITHOUT_DIFFICULTY = "without_difficulty"
    WITH_DIFFICULTY = "with_difficulty"


def component_regions(weights: ArrayLike) -> list[Region]:
    """Region of each component from its flexibility weight.

    Args:
        weights: (K,) mixing probabilities pi_k, summing to 1.

    Returns:
        One :class:`Region` per component: without difficulty iff ``pi_k >= 1/K``.
    """
    w = check_array(weights, "weights", shape=(None,))
    if w.size == 0 or np.any(w < 0) or not np.isclose(w.sum(), 1.0, atol=1e-6):
        raise InputError(f"weights: expected K >= 1 non-negative values summing to 1, got {w.tolist()}")
    K = w.size
    # seed 003, §III-B: pi_k >= 1/K -> reaching without difficulty (small slack for round-off)
    return [Region.WITHOUT_DIFFICULTY if wk >= 1.0 / K - 1e-12 else Region.WITH_DIFFICULTY for wk in w]


class RegionChoice(NamedTuple):
    """The component chosen for the step-2 placement.

    Attributes:
        component: chosen component l.
        region: its region (may differ from the requested one if none of that kind exists).
        target: (3,) mean mu_l, where the jacket's armhole is placed [m].
        offset: (3,) ``mu_l - p_hand`` [m]; its norm is the paper's offset d_l.
        distance_m: d_l = |p_hand - mu_l| [m].
        fallback: True if no component of the requested region existed.
    """

    component: int
    region: Region
    target: F64
    offset: F64
    distance_m: float
    fallback: bool


def choose_component(
    p_hand: ArrayLike,
    weights: ArrayLike,
    means: ArrayLike,
    region: Region = Region.WITHOUT_DIFFICULTY,
    weighted: bool = True,
) -> RegionChoice:
    """Step-2 component of Table I: eq. (4) over the components of the requested region.

    Args:
        p_hand: (3,) current hand position p_rh, same frame as ``means`` [m].
        weights: (K,) pi_k.
        means: (K, 3) mu_k [m].
        region: ``WITHOUT_DIFFICULTY`` (the paper's experiment) or ``WITH_DIFFICULTY`` (rehabilitation).
        weighted: True minimises ``pi_k d_k`` exactly as eq. (4) is printed; False minimises ``d_k``
            (the nearest component).

    Returns:
        The chosen :class:`RegionChoice`.
    """
    p = check_vector(p_hand, "p_hand", 3)
    w = check_array(weights, "weights", shape=(None,))
    mu = check_array(means, "means", shape=(w.size, 3))
    regions = component_regions(w)
    # seed 003, eq. (3): d_k = |p_rh - mu_k|
    d = np.linalg.norm(mu - p, axis=1)
    cand = [k for k, r in enumerate(regions) if r == region]
    fallback = not cand
    if fallback:
        cand = list(range(w.size))
    # seed 003, eq. (4): l = argmin_k pi_k d_k  s.t. component k is in the requested region
    score = w * d if weighted else d
    idx = min(cand, key=lambda k: (float(score[k]), k))
    return RegionChoice(idx, regions[idx], mu[idx].copy(), mu[idx] - p, float(d[idx]), fallback)


def region_volume_m3(weights: ArrayLike, means: ArrayLike, covariances: ArrayLike,
                     region: Region | None = None) -> float:
    """Volume [m^3] of the one-sigma ellipsoid of a movement space (or of one of its regions).

    The components of ``region`` (all if None), their weights renormalised, are moment-matched to one
    Gaussian (law of total covariance: ``S = sum_k w_k (Sigma_k + (mu_k - m)(mu_k - m)^T)``); the volume
    is ``4/3 pi sqrt(det S)``. 0 if the region has no component.

    Args:
        weights: (K,) pi_k; means: (K, 3) mu_k [m]; covariances: (K, 3, 3) Sigma_k [m^2].
    """
    w = check_array(weights, "weights", shape=(None,))
    mu = check_array(means, "means", shape=(w.size, 3))
    cov = check_array(covariances, "covariances", shape=(w.size, 3, 3))
    keep = np.ones(w.size, bool) if region is None else np.array([r == region for r in component_regions(w)])
    if not keep.any():
        return 0.0
    wk = w[keep] / w[keep].sum()
    m = wk @ mu[keep]
    d = mu[keep] - m
    S = np.einsum("k,kij->ij", wk, cov[keep]) + np.einsum("k,ki,kj->ij", wk, d, d)
    return float(4.0 / 3.0 * np.pi * np.sqrt(max(np.linalg.det(S), 0.0)))

"""User models: Figueiredo-Jain GMM movement spaces, reaching regions and user profiles (seed 003).

Notation (seed 003, §III-B): joint m of an upper body observed over N frames gives samples
``J^m = {J_1^m ... J_N^m}`` (3-D positions in the robot frame [m]); its movement space is the mixture
``p(J^m) = sum_k pi_k^m N(J^m | mu_k^m, Sigma_k^m)`` with K^m components chosen by the Figueiredo-Jain
MML criterion; pi_k^m is the flexibility weight of component k.

Names load on first use, so ``dressbot.usermodel.store`` (the shoe's profile store) does not import
scikit-learn, which :class:`FigueiredoJainGMM` builds on (~1-3 s here).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
    from dressbot.usermodel.regions import Region, RegionChoice, choose_component, component_regions, region_volume_m3

_WHERE = {
    "FigueiredoJainGMM": "dressbot.usermodel.fj_gmm",
    "Region": "dressbot.usermodel.regions",
    "RegionChoice": "dressbot.usermodel.regions",
    "choose_component": "dressbot.usermodel.regions",
    "component_regions": "dressbot.usermodel.regions",
    "region_volume_m3": "dressbot.usermodel.regions",
}

__all__ = ["FigueiredoJainGMM", "Region", "RegionChoice", "choose_component", "component_regions", "region_volume_m3"]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'dressbot.usermodel' has no attribute {name!r}")

"""Per-user movement-space profiles in the shared SQLite store (namespace ``"jacket"``).

A profile holds, for each of the eight upper-body joints (seed 003 §III-B), the Figueiredo-Jain GMM of
its observed positions (robot frame [m]) with the reaching regions, the user's joint-range limits if
known, and a bounded history of observations.  :func:`update_profile` adds new observations and refits
the models (online adaptation, the paper's future work), in one atomic read-modify-write of the store.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
from dressbot.usermodel.regions import component_regions
from dressbot.usermodel.store import ProfileStore

F64 = NDArray[np.float64]

NAMESPACE = "jacket"
SCHEMA_VERSION = 1
JOINT_NAMES: tuple[str, ...] = (
    "l_shoulder", "r_shoulder", "l_upper_arm", "r_upper_arm", "l_forearm", "r_forearm", "l_hand", "r_hand",
)

__all__ = ["JointModel", "NAMESPACE", "fit_joint_models", "load_joint_model", "update_profile"]


@dataclass(frozen=True)
class JointModel:
    """A stored movement-space model of one joint (robot frame)."""

    weights: F64
    means: F64
    covariances: F64
    regions: tuple[str, ...]
    n_samples: int


def _fit(X: F64, k_max: int, seed: int) -> dict[str, Any] | None:
    X = X[np.all(np.isfinite(X), axis=1)]
    if len(X) < 20:
        return None
    g = FigueiredoJainGMM(k_max=min(k_max, max(1, len(X) // 10)), random_state=seed).fit(X)
    return {"weights": g.weights_.tolist(), "means": g.means_.tolist(), "covariances": g.covariances_.tolist(),
            "regions": [r.value for r in component_regions(g.weights_)], "n_samples": int(len(X))}


def fit_joint_models(joints: ArrayLike, k_max: int = 10, seed: int = 0) -> dict[str, dict[str, Any] | None]:
    """FJ models of every joint from observations (N, 8, 3) [m] (NaN rows = joint not seen)."""
    J = check_array(joints, "joints", shape=(None, 8, 3), allow_nan=True)
    return {name: _fit(J[:, k, :], k_max, seed + k) for k, name in enumerate(JOINT_NAMES)}


def update_profile(store: ProfileStore, user: str, joints: ArrayLike,
                   limits_rad: Sequence[Sequence[float]] | None = None, max_history: int = 3000,
                   k_max: int = 10, seed: int = 0) -> dict[str, Any]:
    """Add observations (N, 8, 3) [m] to ``user``'s profile and refit the joint models; returns the payload.

    The history keeps the newest ``max_history`` observations per joint.  ``limits_rad`` (8, 2) stores
    known joint ranges (e.g. from a therapist) with the profile.
    """
    J = check_array(joints, "joints", shape=(None, 8, 3), allow_nan=True)
    if max_history < 20:
        raise InputError(f"max_history: expected >= 20, got {max_history}")

    def fn(old: dict[str, Any] | None) -> dict[str, Any]:
        hist = np.array(old["history"], dtype=float) if old and old.get("history") else np.zeros((0, 8, 3))
        hist = np.concatenate([hist.reshape(-1, 8, 3), J])[-max_history:]
        payload: dict[str, Any] = {
            "history": np.where(np.isfinite(hist), hist, None).tolist(),  # type: ignore[call-overload]
            "models": fit_joint_models(hist, k_max, seed),
            "n_updates": (old or {}).get("n_updates", 0) + 1,
            "limits_rad": limits_rad if limits_rad is not None else (old or {}).get("limits_rad"),
        }
        return payload

    return store.update(user, NAMESPACE, fn, SCHEMA_VERSION).payload


def load_joint_model(store: ProfileStore, user: str, joint: str = "r_hand") -> JointModel:
    """The stored model of one joint.

    Raises:
        UnknownProfileError / CorruptProfileError: from the store; InputError: no model for that joint.
    """
    if joint not in JOINT_NAMES:
        raise InputError(f"joint: {joint!r} is not one of {', '.join(JOINT_NAMES)}")
    prof = store.read(user, NAMESPACE, schema_version=SCHEMA_VERSION)
    m = prof.payload.get("models", {}).get(joint)
    if m is None:
        raise InputError(f"profile {user!r}: no movement model for {joint} (too few observations)")
    return JointModel(np.array(m["weights"]), np.array(m["means"]), np.array(m["covariances"]),
                      tuple(m["regions"]), int(m["n_samples"]))

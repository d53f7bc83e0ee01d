"""Tiny helpers to emit MJCF text (numbers formatted once, rotations as quaternions)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.transforms import matrix_from_rpy, quat_from_matrix


def fmt(values: Iterable[float] | ArrayLike) -> str:
    """Space-separated numbers with 9 significant digits."""
    return " ".join(f"{float(v):.9g}" for v in np.asarray(values, dtype=float).ravel())


def quat_attr_from_rpy(rpy_rad: ArrayLike) -> str:
    """MJCF ``quat`` attribute (w x y z) of a URDF rpy [rad]."""
    return fmt(quat_from_matrix(matrix_from_rpy(rpy_rad)))


def capsule_between(p0: ArrayLike, p1: ArrayLike, radius_m: float, **attrs: str) -> str:
    """A capsule geom from ``p0`` to ``p1`` (body frame) [m]; degenerates to a sphere when too short."""
    a = np.asarray(p0, dtype=float)
    b = np.asarray(p1, dtype=float)
    extra = " ".join(f'{k}="{v}"' for k, v in attrs.items())
    if np.linalg.norm(b - a) < 1e-6:
        return f'<geom type="sphere" pos="{fmt(a)}" size="{radius_m:.9g}" {extra}/>'
    return f'<geom type="capsule" fromto="{fmt(np.concatenate([a, b]))}" size="{radius_m:.9g}" {extra}/>'

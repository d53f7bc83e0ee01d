"""Shared constants and small helpers of the human models (colours, rotations, checks)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.core.transforms import matrix_from_rpy

F64 = NDArray[np.float64]
Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]

#: Colour of the mannequins (matte skin-beige plastic) [rgba 0..1].
MANNEQUIN_RGBA: RGBA = (0.87, 0.74, 0.62, 1.0)
#: Colour of props (stands, seat) [rgba].
PROP_RGBA: RGBA = (0.45, 0.45, 0.48, 1.0)
#: Default clothing colour of a simulated user's shirt/trousers when not using the labelling colours.
SHIRT_RGBA: RGBA = (0.35, 0.42, 0.55, 1.0)
TROUSERS_RGBA: RGBA = (0.25, 0.25, 0.3, 1.0)
SKIN_RGBA: RGBA = (0.80, 0.62, 0.50, 1.0)

SIDES = ("left", "right")


def check_side(side: str, name: str = "side") -> str:
    """Return ``side`` if it is ``"left"`` or ``"right"`` (the subject's own left/right)."""
    if side not in SIDES:
        raise InputError(f"{name}: {side!r} is not one of 'left', 'right'")
    return side


def lateral_sign(side: str) -> float:
    """+1 for the subject's left (+y of a body frame with x forward, z up), -1 for the right."""
    return 1.0 if check_side(side) == "left" else -1.0


def rotation_from_rpy(rpy_rad: ArrayLike, name: str) -> F64:
    """URDF roll-pitch-yaw [rad] -> (3, 3) rotation, validating the argument."""
    return matrix_from_rpy(check_array(rpy_rad, name, shape=(3,)))


def unit(v: ArrayLike) -> F64:
    """``v / |v|`` (raises :class:`InputError` for a zero vector)."""
    a = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise InputError("direction: zero-length vector")
    return a / n


def rotation_taking_z_to(direction: ArrayLike, up_hint: ArrayLike = (0.0, 0.0, 1.0)) -> F64:
    """A rotation whose z column is ``direction`` and whose y column is closest to ``up_hint``."""
    z = unit(direction)
    y = np.asarray(up_hint, dtype=float) - np.dot(up_hint, z) * z
    if np.linalg.norm(y) < 1e-9:
        y = np.array([1.0, 0.0, 0.0]) - z[0] * z
    y = unit(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def tuple3(v: ArrayLike) -> Vec3:
    a = np.asarray(v, dtype=float).reshape(3)
    return (float(a[0]), float(a[1]), float(a[2]))


class JointSpaceMixin:
    """Joint-space read-outs shared by the articulated people (``joint_names``, ``prefix``, ``_ranges``)."""

    joint_names: tuple[str, ...]
    prefix: str
    _ranges: F64

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def mjcf_joint_names(self) -> tuple[str, ...]:
        """Joint names as they appear in the MJCF (with the prefix)."""
        return tuple(self.prefix + j for j in self.joint_names)

    def joint_ranges(self) -> F64:
        """(n_joints, 2) lower/upper limits [rad] (slides [m]) in :attr:`joint_names` order (narrowed ones included)."""
        return self._ranges.copy()

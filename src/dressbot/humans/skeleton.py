"""25-joint Kinect v2 skeleton read-out from any dressbot human body.

Names are the Kinect for Windows SDK 2.0 ``JointType`` names in their enumeration order. ``Left`` and
``Right`` are the **subject's own** (anatomical) left and right, whatever the camera's view.

Each joint has a tracking state like the SDK's ``TrackingState``: ``TRACKED`` (a body point of the
model), ``INFERRED`` (a plausible point the model does not have, e.g. the hips of a mannequin without
legs) and ``NOT_TRACKED`` (no estimate; the position is NaN, never a silent zero).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.errors import InputError
from dressbot.humans._common import F64

#: Kinect v2 JointType names in SDK order (index = JointType value).
KINECT_JOINTS: tuple[str, ...] = (
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
)


class TrackingState(IntEnum):
    """Kinect v2 ``TrackingState`` values."""

    NOT_TRACKED = 0
    INFERRED = 1
    TRACKED = 2


class KinectSkeleton(Mapping[str, F64]):
    """A read-only mapping ``JointType name -> (3,) position [m]`` (world frame) with tracking states.

    Iterates over all 25 names in SDK order. Not-tracked joints hold ``[nan, nan, nan]``.

    Attributes:
        states: ``name -> TrackingState``.
    """

    def __init__(self, positions: Mapping[str, F64], states: Mapping[str, TrackingState]) -> None:
        missing = [k for k in KINECT_JOINTS if k not in positions or k not in states]
        unknown = [k for k in positions if k not in KINECT_JOINTS]
        if missing or unknown:
            raise InputError(f"KinectSkeleton: missing joints {missing}, unknown joints {unknown}")
        self._positions = {k: np.array(positions[k], dtype=float).reshape(3) for k in KINECT_JOINTS}
        for v in self._positions.values():
            v.flags.writeable = False
        self.states: dict[str, TrackingState] = {k: TrackingState(states[k]) for k in KINECT_JOINTS}

    @classmethod
    def from_partial(
        cls, positions: Mapping[str, F64], states: Mapping[str, TrackingState] | None = None
    ) -> KinectSkeleton:
        """Fill the joints not given with NaN / ``NOT_TRACKED``; given joints default to ``TRACKED``."""
        unknown = [k for k in positions if k not in KINECT_JOINTS]
        if unknown:
            raise InputError(f"positions: unknown Kinect joint names {unknown}; valid: {', '.join(KINECT_JOINTS)}")
        nan = np.full(3, np.nan)
        pos = {k: np.asarray(positions[k], dtype=float) if k in positions else nan for k in KINECT_JOINTS}
        st = {
            k: (states[k] if states and k in states else TrackingState.TRACKED)
            if k in positions
            else TrackingState.NOT_TRACKED
            for k in KINECT_JOINTS
        }
        return cls(pos, st)

    def __getitem__(self, name: str) -> F64:
        if name not in self._positions:
            raise KeyError(f"{name!r} is not a Kinect v2 joint; valid: {', '.join(KINECT_JOINTS)}")
        return self._positions[name]

    def __iter__(self) -> Iterator[str]:
        return iter(KINECT_JOINTS)

    def __len__(self) -> int:
        return len(KINECT_JOINTS)

    @property
    def tracked(self) -> dict[str, bool]:
        """``name -> True`` if the state is TRACKED or INFERRED (a usable position)."""
        return {k: s != TrackingState.NOT_TRACKED for k, s in self.states.items()}

    def as_array(self) -> F64:
        """(25, 3) positions in SDK order [m] (NaN rows for not-tracked joints)."""
        return np.array([self._positions[k] for k in KINECT_JOINTS])

    def transformed(self, T_new_world: F64) -> KinectSkeleton:
        """The same skeleton expressed in another frame (e.g. a camera's): ``p_new = T_new_world @ p``."""
        T = np.asarray(T_new_world, dtype=float)
        pos = {k: T[:3, :3] @ v + T[:3, 3] for k, v in self._positions.items()}
        return KinectSkeleton(pos, self.states)


#: Kinect v2 name -> dressbot point name (``left``/``right`` = the subject's own side).
KINECT_TO_POINT: dict[str, str] = {
    "SpineBase": "spine_base",
    "SpineMid": "spine_mid",
    "Neck": "neck",
    "Head": "head",
    "SpineShoulder": "spine_shoulder",
    **{
        f"{kj}{side.capitalize()}": f"{side}_{pt}"
        for side in ("left", "right")
        for kj, pt in (
            ("Shoulder", "shoulder"),
            ("Elbow", "elbow"),
            ("Wrist", "wrist"),
            ("Hand", "hand"),
            ("HandTip", "fingertip"),
            ("Thumb", "thumb"),
            ("Hip", "hip"),
            ("Knee", "knee"),
            ("Ankle", "ankle"),
            ("Foot", "foot"),
        )
    },
}


def skeleton_from_points(
    points: Mapping[str, F64], inferred: tuple[str, ...] = (), index: int | None = None
) -> KinectSkeleton:
    """Build a Kinect v2 skeleton from a model's named points.

    Args:
        points: dressbot point names (``spine_base``, ``left_elbow`` ...) -> (3,) or (n, 3) positions [m].
        inferred: point names that are plausible stand-ins rather than body points (state ``INFERRED``).
        index: row to take when the points are batched (n, 3).

    Returns:
        Kinect joints present in ``points`` are TRACKED (or INFERRED); the others NOT_TRACKED (NaN).
    """
    pos: dict[str, F64] = {}
    states: dict[str, TrackingState] = {}
    for kj, name in KINECT_TO_POINT.items():
        if name in points:
            p = np.asarray(points[name], dtype=float)
            pos[kj] = p[index] if index is not None else p
            states[kj] = TrackingState.INFERRED if name in inferred else TrackingState.TRACKED
    return KinectSkeleton.from_partial(pos, states)


def skeleton(body: object, q: ArrayLike | None = None) -> KinectSkeleton:
    """Kinect v2 read-out of any dressbot human body (``Hand``, ``Mannequin``, ``UpperBody``, ``SeatedUser``).

    Args:
        body: a human model with a ``skeleton`` method.
        q: joint vector (n_joints,) of an articulated body; ``None`` = its neutral/rest pose. Rigid bodies
            (hand, mannequin) take no ``q``.

    Returns:
        The 25-joint :class:`KinectSkeleton` in the world frame (subject's own left/right).
    """
    method = getattr(body, "skeleton", None)
    if method is None:
        raise InputError(f"body: {type(body).__name__} has no skeleton read-out")
    if q is None:
        out = method()
    elif getattr(body, "joint_names", None) is None:
        raise InputError(f"q: {type(body).__name__} is rigid and takes no joint vector")
    else:
        out = method(q)
    if not isinstance(out, KinectSkeleton):
        raise InputError(f"body: {type(body).__name__}.skeleton() did not return a KinectSkeleton")
    return out

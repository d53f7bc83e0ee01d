"""Articulated human arm shared by the upper-body (seed 003) and seated-user (seed 002) models.

Joint conventions (body frame B: x forward, y to the subject's left, z up). At zero joint values the arm
hangs straight down beside the trunk with the palm facing the thigh (anatomical "neutral"). The shoulder
is a chain of three hinges at the joint centre, applied in this order:

1. ``{side}_shoulder_flexion``: positive raises the arm forwards (sagittal plane), 90 deg = horizontal
   forwards, 180 deg = straight up;
2. ``{side}_shoulder_abduction``: positive raises the arm sideways away from the body (frontal plane at
   zero flexion; after 90 deg flexion it becomes horizontal abduction);
3. ``{side}_shoulder_rotation``: rotation about the upper-arm axis, positive = internal (medial);

then ``{side}_elbow_flexion`` (0 = straight, positive bends the forearm forwards/up) and optionally
``{side}_wrist_flexion`` (positive = towards the palm). The same signs hold for both sides (mirrored axes).

Default ranges [deg] are the normal adult active ranges of motion of the American Academy of Orthopaedic
Surgeons (Greene & Heckman 1994): shoulder flexion -60..180 (extension 60), abduction -40..180, rotation
-90 (external)..70 (internal), elbow flexion 0..150, wrist -70 (extension)..80 (flexion). A mobility
limitation narrows them (:meth:`ArmRanges.limited`). Negative abduction (adduction) is meant with
flexion (pointing or reaching across the body, horizontal adduction); with the arm down it passes into
the trunk. Human geoms do not collide with each other in MuJoCo, so samplers that need realistic poses
reject those with :meth:`UpperBody.arm_in_trunk`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace

import numpy as np

from dressbot.core.errors import InputError
from dressbot.humans._common import F64, RGBA, lateral_sign
from dressbot.humans._tree import Geom, Joint, Link, capsule_geom
from dressbot.humans.anthropometry import BodySize

ARM_JOINTS: tuple[str, ...] = (
    "shoulder_flexion",
    "shoulder_abduction",
    "shoulder_rotation",
    "elbow_flexion",
    "wrist_flexion",
)


def _deg(lo: float, hi: float) -> tuple[float, float]:
    return (math.radians(lo), math.radians(hi))


@dataclass(frozen=True)
class ArmRanges:
    """Joint ranges of one arm, (lower, upper) [rad] per joint (see the module docstring for signs).

    Attributes:
        shoulder_flexion_rad, shoulder_abduction_rad, shoulder_rotation_rad, elbow_flexion_rad,
        wrist_flexion_rad: (lower, upper) limits [rad]; defaults are AAOS normal ranges.
    """

    shoulder_flexion_rad: tuple[float, float] = _deg(-60.0, 180.0)
    shoulder_abduction_rad: tuple[float, float] = _deg(-40.0, 180.0)
    shoulder_rotation_rad: tuple[float, float] = _deg(-90.0, 70.0)
    elbow_flexion_rad: tuple[float, float] = _deg(0.0, 150.0)
    wrist_flexion_rad: tuple[float, float] = _deg(-70.0, 80.0)

    def __post_init__(self) -> None:
        for f in fields(self):
            lo, hi = getattr(self, f.name)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise InputError(f"ArmRanges.{f.name}: expected (lower, upper) with lower <= upper, got {(lo, hi)}")

    def get(self, joint: str) -> tuple[float, float]:
        """Range of ``joint`` (one of ``ARM_JOINTS``) [rad]."""
        if joint not in ARM_JOINTS:
            raise InputError(f"joint: {joint!r} is not one of {', '.join(ARM_JOINTS)}")
        lo, hi = getattr(self, f"{joint}_rad")
        return (float(lo), float(hi))

    def limited(self, **limits_deg: float) -> ArmRanges:
        """Ranges narrowed by a mobility limitation, e.g. ``limited(shoulder_abduction_max=60)``.

        Keyword names are ``<joint>_max`` / ``<joint>_min`` in [deg]; a limit can only narrow a range
        (it is intersected with the current one).

        Raises:
            InputError: for an unknown keyword or a limit that leaves an empty range.
        """
        out = self
        for key, value in limits_deg.items():
            joint, _, bound = key.rpartition("_")
            if joint not in ARM_JOINTS or bound not in ("min", "max"):
                valid = ", ".join(f"{j}_max/_min" for j in ARM_JOINTS)
                raise InputError(f"limited: unknown limit {key!r}; valid: {valid}")
            lo, hi = out.get(joint)
            v = math.radians(float(value))
            lo, hi = (lo, min(hi, v)) if bound == "max" else (max(lo, v), hi)
            if lo > hi:
                raise InputError(f"limited: {key}={value} deg leaves an empty range for {joint}")
            out = replace(out, **{f"{joint}_rad": (lo, hi)})
        return out


def arm_links(
    side: str,
    parent: str,
    p_parent_shoulder: F64,
    size: BodySize,
    ranges: ArmRanges,
    colours: Mapping[str, RGBA],
    with_wrist: bool = True,
) -> list[Link]:
    """Links ``{side}_upper_arm``, ``{side}_forearm``, ``{side}_hand`` of one articulated arm.

    Args:
        side: ``"left"`` or ``"right"``.
        parent: name of the trunk link holding the shoulder.
        p_parent_shoulder: (3,) shoulder joint centre in the parent (body) frame [m].
        size: segment lengths and radii.
        ranges: joint ranges.
        colours: rgba of ``{side}_upper_arm``, ``{side}_forearm``, ``{side}_hand``.
        with_wrist: add the wrist flexion hinge.

    Sites: ``{side}_elbow``, ``{side}_wrist``, ``{side}_hand`` (hand centre), ``{side}_fingertip``,
    ``{side}_thumb``.
    """
    s = lateral_sign(side)
    # Arm link frame at q = 0: z along the hanging arm (down, -z_B), x forward (x_B), y = z x x = -y_B.
    # Hinge axes in it: flexion +y, abduction (s, 0, 0), internal rotation (0, 0, s), elbow +y,
    # wrist (-s, 0, 0), with s = +1 for the left arm, -1 for the right (mirrored).
    R0 = np.diag([1.0, -1.0, -1.0])
    lua, lfa, lh = size.upper_arm_length_m, size.forearm_length_m, size.hand_length_m
    r = ranges
    shoulder_joints = (
        Joint(f"{side}_shoulder_flexion", (0.0, 1.0, 0.0), r.shoulder_flexion_rad),
        Joint(f"{side}_shoulder_abduction", (s, 0.0, 0.0), r.shoulder_abduction_rad),
        Joint(f"{side}_shoulder_rotation", (0.0, 0.0, s), r.shoulder_rotation_rad),
    )
    wrist = (Joint(f"{side}_wrist_flexion", (-s, 0.0, 0.0), r.wrist_flexion_rad),) if with_wrist else ()
    hand_geom = Geom(
        f"{side}_hand",
        "box",
        (size.hand_breadth_m / 2, size.hand_thickness_m / 2, lh / 2),
        (0.0, 0.0, lh / 2),
        rgba=colours[f"{side}_hand"],
    )
    return [
        Link(
            f"{side}_upper_arm",
            parent,
            np.asarray(p_parent_shoulder, dtype=float),
            R0,
            joints=shoulder_joints,
            geoms=(
                capsule_geom(
                    f"{side}_upper_arm", (0, 0, 0), (0, 0, lua), size.upper_arm_radius_m, colours[f"{side}_upper_arm"]
                ),
            ),
        ),
        Link(
            f"{side}_forearm",
            f"{side}_upper_arm",
            np.array([0.0, 0.0, lua]),
            joints=(Joint(f"{side}_elbow_flexion", (0.0, 1.0, 0.0), r.elbow_flexion_rad),),
            geoms=(
                capsule_geom(
                    f"{side}_forearm", (0, 0, 0), (0, 0, lfa), size.forearm_radius_m, colours[f"{side}_forearm"]
                ),
            ),
            sites={f"{side}_elbow": (0.0, 0.0, 0.0)},
        ),
        Link(
            f"{side}_hand",
            f"{side}_forearm",
            np.array([0.0, 0.0, lfa]),
            joints=wrist,
            geoms=(hand_geom,),
            sites={
                f"{side}_wrist": (0.0, 0.0, 0.0),
                f"{side}_hand": (0.0, 0.0, 0.45 * lh),
                f"{side}_fingertip": (0.0, 0.0, lh),
                f"{side}_thumb": (size.hand_breadth_m / 2 - 0.008, 0.0, 0.45 * lh),
            },
        ),
    ]


def hand_radius_m(size: BodySize) -> float:
    """Perimeter-equivalent radius of the flat hand, fingers together [m] (Ramanujan's ellipse)."""
    a, b = size.hand_breadth_m / 2, size.hand_thickness_m / 2
    return (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b))) / 2

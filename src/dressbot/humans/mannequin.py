"""Soft mannequin with both arms stretched towards the robot (seed 001, §4 and Fig. 4).

In seed 001 the mannequin's arms are "open and given support by a metallic stand", both "facing towards
robot", and the posture is varied by the *angle of inclination*: "the angle between arm of mannequin and
horizontal axis ... +ve when arms are inclined upward" (Fig. 4), changed in 5 degree steps.

Here the arms are straight (shoulder, elbow, wrist and fingertip on one line), so the inclination is
the elevation of the shoulder -> wrist line above the horizontal plane; an optional horizontal angle
splays both arms outwards symmetrically. Hands are flat with the fingers together, palms down. A
vertical stand supports each forearm at its middle and a column holds the torso. The model is rigid:
the MJCF has no joints; build a new one per posture (it compiles in milliseconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from dressbot.core.checks import check_in_range, check_positive
from dressbot.core.geometry import BodyCapsule
from dressbot.core.transforms import rot_z
from dressbot.humans._common import (
    F64,
    MANNEQUIN_RGBA,
    PROP_RGBA,
    RGBA,
    SIDES,
    Vec3,
    check_side,
    lateral_sign,
    rotation_taking_z_to,
    tuple3,
)
from dressbot.humans._tree import Geom, KinematicTree, Link, capsule_geom
from dressbot.humans._trunk import trunk_link
from dressbot.humans.anthropometry import BodySize
from dressbot.humans.skeleton import KinectSkeleton, skeleton_from_points


@dataclass(frozen=True)
class MannequinParams:
    """Placement, size and arm posture of the seed 001 mannequin.

    Attributes:
        size: segment lengths and radii (:class:`BodySize`; shoulder width = ``size.shoulder_width_m``).
        p_world_base: SpineBase (pelvis centre) in the world [m]; default 1.15 m in front of a robot at
            the origin with the shoulders 1.18 m above the floor (0.25 m above Baxter's base frame).
        yaw_rad: heading of the mannequin's forward axis x_B in the world [rad]; default pi (facing -x,
            i.e. facing a robot at the origin).
        inclination_deg: angle of inclination of both arms above the horizontal [deg] (seed 001 Fig. 4;
            positive = upwards).
        left_inclination_deg, right_inclination_deg: per-arm overrides of ``inclination_deg`` [deg]
            (``None`` = the common value), for asymmetric postures.
        horizontal_angle_deg: each arm's angle away from straight ahead in the horizontal plane [deg];
            positive = outwards (arms apart), 0 = arms parallel.
        with_stands: draw the forearm stands and the torso column down to ``floor_z_m``.
        floor_z_m: floor height [m].
        stand_radius_m: radius of the metal stand rods [m].
        rgba: mannequin colour; stand_rgba: colour of the stands.
    """

    size: BodySize = field(default_factory=BodySize)
    p_world_base: Vec3 = (1.15, 0.0, 0.675)
    yaw_rad: float = math.pi
    inclination_deg: float = 0.0
    left_inclination_deg: float | None = None
    right_inclination_deg: float | None = None
    horizontal_angle_deg: float = 0.0
    with_stands: bool = True
    floor_z_m: float = 0.0
    stand_radius_m: float = 0.012
    rgba: RGBA = MANNEQUIN_RGBA
    stand_rgba: RGBA = PROP_RGBA

    def validate(self) -> None:
        check_in_range(self.inclination_deg, "MannequinParams.inclination_deg", -80.0, 80.0)
        for name in ("left_inclination_deg", "right_inclination_deg"):
            v = getattr(self, name)
            if v is not None:
                check_in_range(v, f"MannequinParams.{name}", -80.0, 80.0)
        check_in_range(self.horizontal_angle_deg, "MannequinParams.horizontal_angle_deg", -30.0, 80.0)
        check_positive(self.stand_radius_m, "MannequinParams.stand_radius_m")

    def __post_init__(self) -> None:
        self.validate()


class Mannequin:
    """The posed seed 001 mannequin: points, arm capsules, Kinect skeleton and MJCF.

    Args:
        params: :class:`MannequinParams`.
        prefix: MJCF name prefix (default ``"mq_"``); sites are ``prefix + point`` (e.g. ``mq_left_wrist``).

    Points (world, [m]): ``spine_base, spine_mid, spine_shoulder, neck, head``, per side ``{side}_hip``
    (plausible, no legs), ``{side}_shoulder, {side}_elbow, {side}_wrist, {side}_hand`` (hand centre),
    ``{side}_fingertip, {side}_thumb``.
    """

    def __init__(self, params: MannequinParams | None = None, prefix: str = "mq_") -> None:
        self.params = params if params is not None else MannequinParams()
        self.prefix = prefix
        self.tree = KinematicTree(self._links(), prefix)

    @property
    def R_world_body(self) -> F64:
        """(3, 3) body frame B (x forward, y left, z up) in the world."""
        return rot_z(self.params.yaw_rad)

    def inclination_deg(self, side: str) -> float:
        """The set inclination of one arm [deg] (its override, else the common value)."""
        own = self.params.left_inclination_deg if check_side(side) == "left" else self.params.right_inclination_deg
        return self.params.inclination_deg if own is None else own

    def arm_direction_body(self, side: str) -> F64:
        """(3,) unit direction shoulder -> fingertip of one arm in frame B."""
        s = lateral_sign(side)
        inc = math.radians(self.inclination_deg(side))
        hor = math.radians(self.params.horizontal_angle_deg)
        return np.array([math.cos(inc) * math.cos(hor), s * math.cos(inc) * math.sin(hor), math.sin(inc)])

    @property
    def hand_radius_m(self) -> float:
        """Perimeter-equivalent radius of the flat hand (fingers together) [m]."""
        a, b = self.params.size.hand_breadth_m / 2, self.params.size.hand_thickness_m / 2
        return math.pi * (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b))) / (2 * math.pi)

    def _links(self) -> list[Link]:
        p = self.params
        sz = p.size
        rgba = p.rgba
        stands: list[Geom] = []
        floor_b = p.floor_z_m - p.p_world_base[2]
        shoulder_b = {
            side: np.array([0.0, lateral_sign(side) * sz.shoulder_width_m / 2, sz.trunk_length_m]) for side in SIDES
        }
        if p.with_stands:
            pelvis_bottom = -0.08 * sz.stature_m / 1.755
            if floor_b < pelvis_bottom:
                stands.append(capsule_geom("column", (0, 0, floor_b), (0, 0, pelvis_bottom), 0.025, p.stand_rgba))
            for side in SIDES:
                u = self.arm_direction_body(side)
                mid = shoulder_b[side] + u * (sz.upper_arm_length_m + 0.5 * sz.forearm_length_m)
                top = mid[2] - sz.forearm_radius_m
                if top > floor_b:
                    stands.append(
                        capsule_geom(
                            f"{side}_stand",
                            (mid[0], mid[1], floor_b),
                            (mid[0], mid[1], top),
                            p.stand_radius_m,
                            p.stand_rgba,
                        )
                    )
                    stands.append(
                        Geom(
                            f"{side}_cradle",
                            "box",
                            (0.02, 0.03, 0.004),
                            (mid[0], mid[1], top),
                            rgba=p.stand_rgba,
                        )
                    )
        colours = {k: rgba for k in ("torso", "head", "pelvis", "left_shoulder", "right_shoulder")}
        links = [
            trunk_link(
                "torso",
                np.asarray(p.p_world_base, dtype=float),
                self.R_world_body,
                sz,
                colours,
                tuple(stands),
            )
        ]
        for side in SIDES:
            u = self.arm_direction_body(side)
            R_arm = rotation_taking_z_to(u, (0.0, 0.0, 1.0))  # y ~ up: palms down
            thumb_x = -lateral_sign(side) * (sz.hand_breadth_m / 2 - 0.008)  # medial side, palm down
            hl = sz.hand_length_m
            links += [
                Link(
                    f"{side}_upper_arm",
                    "torso",
                    shoulder_b[side],
                    R_arm,
                    geoms=(
                        capsule_geom(
                            f"{side}_upper_arm",
                            (0, 0, 0),
                            (0, 0, sz.upper_arm_length_m),
                            sz.upper_arm_radius_m,
                            rgba,
                        ),
                    ),
                ),
                Link(
                    f"{side}_forearm",
                    f"{side}_upper_arm",
                    np.array([0.0, 0.0, sz.upper_arm_length_m]),
                    geoms=(
                        capsule_geom(
                            f"{side}_forearm",
                            (0, 0, 0),
                            (0, 0, sz.forearm_length_m),
                            sz.forearm_radius_m,
                            rgba,
                        ),
                    ),
                    sites={f"{side}_elbow": (0.0, 0.0, 0.0)},
                ),
                Link(
                    f"{side}_hand",
                    f"{side}_forearm",
                    np.array([0.0, 0.0, sz.forearm_length_m]),
                    geoms=(
                        Geom(
                            f"{side}_hand",
                            "box",
                            (sz.hand_breadth_m / 2, sz.hand_thickness_m / 2, hl / 2),
                            (0.0, 0.0, hl / 2),
                            rgba=rgba,
                        ),
                    ),
                    sites={
                        f"{side}_wrist": (0.0, 0.0, 0.0),
                        f"{side}_hand": (0.0, 0.0, 0.45 * hl),
                        f"{side}_fingertip": (0.0, 0.0, hl),
                        f"{side}_thumb": (thumb_x, 0.0, 0.45 * hl),
                    },
                ),
            ]
        return links

    # ------------------------------------------------------------------ read-outs
    @cached_property
    def points(self) -> dict[str, F64]:
        """All named points in the world [m], (3,) each."""
        return self.tree.site_positions()

    def arm_points(self, side: str) -> dict[str, F64]:
        """``shoulder, elbow, wrist, fingertip`` of one arm in the world [m]."""
        check_side(side)
        return {k: self.points[f"{side}_{k}"] for k in ("shoulder", "elbow", "wrist", "fingertip")}

    def arm_capsules(self, side: str) -> dict[str, BodyCapsule]:
        """``hand`` (wrist -> fingertip), ``forearm`` (elbow -> wrist), ``upper_arm`` (shoulder -> elbow).

        Base = proximal end, tip = distal end, as the garment mechanics expects (a sleeve enters at the
        fingertips and is pulled towards the shoulder). Names are ``{side}_hand`` etc.
        """
        a = self.arm_points(side)
        sz = self.params.size
        return {
            "hand": BodyCapsule(f"{side}_hand", tuple3(a["wrist"]), tuple3(a["fingertip"]), self.hand_radius_m),
            "forearm": BodyCapsule(f"{side}_forearm", tuple3(a["elbow"]), tuple3(a["wrist"]), sz.forearm_radius_m),
            "upper_arm": BodyCapsule(
                f"{side}_upper_arm", tuple3(a["shoulder"]), tuple3(a["elbow"]), sz.upper_arm_radius_m
            ),
        }

    def body_capsules(self) -> dict[str, BodyCapsule]:
        """All six arm capsules keyed ``{side}_{part}``."""
        return {c.name: c for side in SIDES for c in self.arm_capsules(side).values()}

    def measured_inclination_deg(self, side: str) -> float:
        """Inclination of the shoulder -> wrist line above the horizontal plane [deg] (seed 001 Fig. 4)."""
        a = self.arm_points(side)
        d = a["wrist"] - a["shoulder"]
        return math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))

    def skeleton(self) -> KinectSkeleton:
        """Kinect v2 read-out: trunk and arms TRACKED, hips INFERRED, knees/ankles/feet NOT_TRACKED."""
        return skeleton_from_points(self.points, inferred=("left_hip", "right_hip"))

    def mjcf(self, collisions: bool = True) -> str:
        """MJCF ``<body>`` of the rigid mannequin with its stands (``collisions=False``: visual only)."""
        return self.tree.mjcf(collisions=collisions)

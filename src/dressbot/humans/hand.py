"""Mannequin hand with 21 landmarks for glove dressing (seed 000, §III-A and §IV-A).

The hand of seed 000 is a medical-training mannequin's hand with fixed joints, held wide open in front of
the robot; its pose is known. Here it is a parametric rigid hand: sizes and posture are parameters, the
MJCF has no joints (the posture is baked into the body frames), and the Python landmarks equal the
MuJoCo site positions.

Hand frame ``H`` (seed 000, Fig. 3(b): the local frame used by the force/position and force/vision
controllers): origin at the wrist landmark, ``z_H`` distal (wrist -> middle-finger MCP, the direction of
pulling a glove off), ``y_H`` dorsal (normal to the palm, out of the back of the hand), ``x_H = y_H x z_H``.
The thumb lies on the ``+x_H`` side of a right hand and on the ``-x_H`` side of a left hand.

Landmarks (MediaPipe order, index 0..20): wrist; thumb cmc, mcp, ip, tip; index, middle, ring, little
mcp, pip, dip, tip. ``*_tip`` is the end of the finger's surface along its axis.

Segment lengths are fractions of hand length after Buchholz, Armstrong & Goldstein (1992),
"Anthropometric data for describing the kinematics of the human hand", Ergonomics 35(3):261-273.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.checks import check_array, check_in_range, check_positive
from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.core.transforms import quat_from_matrix, rot_x, rot_y, rpy_from_matrix
from dressbot.humans._common import (
    F64,
    MANNEQUIN_RGBA,
    PROP_RGBA,
    RGBA,
    Vec3,
    check_side,
    rotation_from_rpy,
    tuple3,
)
from dressbot.humans._tree import Geom, KinematicTree, Link, capsule_geom
from dressbot.humans.skeleton import KinectSkeleton, TrackingState

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
_THUMB_JOINTS = ("cmc", "mcp", "ip", "tip")
_FINGER_JOINTS = ("mcp", "pip", "dip", "tip")
#: The 21 landmark names in MediaPipe order.
HAND_LANDMARKS: tuple[str, ...] = (
    ("wrist",)
    + tuple(f"thumb_{j}" for j in _THUMB_JOINTS)
    + tuple(f"{f}_{j}" for f in FINGERS[1:] for j in _FINGER_JOINTS)
)

# Buchholz et al. (1992), segment length / hand length: (metacarpal, proximal, middle, distal); the
# thumb has (metacarpal, proximal, distal).
_BUCHHOLZ = {
    "thumb": (0.251, 0.196, 0.158),
    "index": (0.374, 0.265, 0.143, 0.097),
    "middle": (0.373, 0.277, 0.170, 0.108),
    "ring": (0.336, 0.259, 0.165, 0.107),
    "little": (0.295, 0.206, 0.117, 0.093),
}
# Range-of-motion flexion of a closed fist [deg] (MCP, PIP, DIP; thumb: MCP, IP), used for openness < 1.
_FIST_FLEXION_DEG = {"finger": (90.0, 100.0, 80.0), "thumb": (50.0, 80.0)}


@dataclass(frozen=True)
class HandParams:
    """Size and posture of the mannequin hand.

    Attributes:
        side: ``"right"`` or ``"left"`` hand (the subject's own side).
        hand_length_m: wrist crease to the tip of the straight middle finger [m]; default 0.189 m, the
            50th-percentile adult male (Pheasant & Haslegrave, Bodyspace, 3rd ed.).
        hand_breadth_m: palm breadth across the metacarpal heads [m]; default 0.087 m (same source).
        palm_thickness_m: palm thickness dorsal-volar [m]; default 0.030 m.
        finger_radius_m: proximal-phalanx radius per finger (thumb, index, middle, ring, little) [m];
            defaults from finger breadths at the PIP joint of ~19-21 mm.
        distal_taper: distal/proximal radius ratio [-].
        wrist_radius_m: radius of the wrist/forearm stub at the wrist [m] (wrist circumference ~17.5 cm).
        forearm_stub_length_m: length of the forearm stub proximal to the wrist [m].
        p_world_wrist: wrist landmark in the world [m]; default 0.75 m in front of a Baxter at the
            origin, centred in the view of the torso RGB-D camera (``BAXTER_TORSO_L515``).
        rpy_world_hand_rad: URDF roll-pitch-yaw of frame H in the world [rad]; the default
            (0, 0, -pi/2) points the fingers up (+z) with the palm facing -x (towards a robot at the origin).
        spread_deg: angle between adjacent finger axes (index-middle, middle-ring, ring-little) in the
            palm plane [deg], the middle finger is the reference. 0 = fingers together.
        thumb_abduction_deg: thumb metacarpal angle from the middle-finger axis in the palm plane [deg].
        thumb_palmar_deg: thumb metacarpal angle out of the palm plane towards the palm side [deg].
        openness: 1 = fingers straight (palm wide open, the seed 000 mannequin); 0 = closed fist; linear in
            between (MCP 90, PIP 100, DIP 80, thumb MCP 50, IP 80 deg at 0).
        finger_flexion_deg: extra flexion added to each joint of a finger (thumb, index, middle, ring,
            little) [deg]; e.g. a slightly bent mannequin finger.
        rgba: colour of the hand geoms.
        with_stand: draw a vertical rod from the end of the forearm stub down to the floor (the hand
            is "fixed in front of the robot", seed 000 §IV-A).
        floor_z_m: floor height for the stand [m].
    """

    side: Literal["right", "left"] = "right"
    hand_length_m: float = 0.189
    hand_breadth_m: float = 0.087
    palm_thickness_m: float = 0.030
    finger_radius_m: tuple[float, float, float, float, float] = (0.0110, 0.0100, 0.0100, 0.0095, 0.0085)
    distal_taper: float = 0.85
    wrist_radius_m: float = 0.028
    forearm_stub_length_m: float = 0.12
    p_world_wrist: Vec3 = (0.75, 0.0, 0.85)
    rpy_world_hand_rad: Vec3 = (0.0, 0.0, -math.pi / 2)
    spread_deg: float = 10.0
    thumb_abduction_deg: float = 45.0
    thumb_palmar_deg: float = 20.0
    openness: float = 1.0
    finger_flexion_deg: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    rgba: RGBA = field(default=MANNEQUIN_RGBA)
    with_stand: bool = False
    floor_z_m: float = 0.0

    def validate(self) -> None:
        check_side(self.side, "HandParams.side")
        for name in ("hand_length_m", "hand_breadth_m", "palm_thickness_m", "wrist_radius_m"):
            check_positive(getattr(self, name), f"HandParams.{name}")
        check_positive(self.forearm_stub_length_m, "HandParams.forearm_stub_length_m", strict=False)
        if len(self.finger_radius_m) != 5 or min(self.finger_radius_m) <= 0:
            raise InputError(f"HandParams.finger_radius_m: expected 5 radii > 0, got {self.finger_radius_m!r}")
        if len(self.finger_flexion_deg) != 5:
            raise InputError("HandParams.finger_flexion_deg: expected 5 values (thumb..little)")
        check_in_range(self.distal_taper, "HandParams.distal_taper", 0.3, 1.0)
        check_in_range(self.openness, "HandParams.openness", 0.0, 1.0)
        check_in_range(self.spread_deg, "HandParams.spread_deg", -5.0, 30.0)
        check_in_range(self.thumb_abduction_deg, "HandParams.thumb_abduction_deg", 0.0, 90.0)
        check_in_range(self.thumb_palmar_deg, "HandParams.thumb_palmar_deg", -30.0, 90.0)

    def __post_init__(self) -> None:
        self.validate()

    @classmethod
    def from_pose(cls, p_world_wrist: ArrayLike, R_world_hand: ArrayLike, **kwargs: Any) -> HandParams:
        """Parameters with the hand frame H at ``p_world_wrist`` (3,) [m] and ``R_world_hand`` (3, 3).

        Other fields are passed through ``kwargs`` (e.g. ``side``, ``spread_deg``).
        """
        p = check_array(p_world_wrist, "p_world_wrist", shape=(3,))
        R = check_array(R_world_hand, "R_world_hand", shape=(3, 3))
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise InputError("R_world_hand: expected a rotation matrix (orthonormal, det +1)")
        return cls(p_world_wrist=tuple3(p), rpy_world_hand_rad=rpy_from_matrix(R), **kwargs)


class Hand:
    """A posed rigid mannequin hand: landmarks, capsules and MJCF.

    Args:
        params: size and posture (:class:`HandParams`).
        prefix: name prefix of the MJCF bodies/geoms/sites (default ``"hand_"``); site names are
            ``prefix + landmark`` (e.g. ``hand_index_tip``).

    Example:
        >>> hand = Hand(HandParams(spread_deg=12.0))
        >>> hand.landmarks["index_tip"]      # (3,) [m] in the world
        >>> hand.finger_capsules()["index"]  # BodyCapsule MCP -> tip for the glove mechanics
        >>> builder.add_body_xml(hand.mjcf())
    """

    def __init__(self, params: HandParams | None = None, prefix: str = "hand_") -> None:
        self.params = params if params is not None else HandParams()
        self.prefix = prefix
        self.tree = KinematicTree(self._links(), prefix)

    # ------------------------------------------------------------------ geometry
    @property
    def thumb_sign(self) -> float:
        """+1 if the thumb lies on +x_H (right hand), -1 otherwise."""
        return 1.0 if self.params.side == "right" else -1.0

    @property
    def R_world_hand(self) -> F64:
        """(3, 3) orientation of frame H in the world."""
        return rotation_from_rpy(self.params.rpy_world_hand_rad, "HandParams.rpy_world_hand_rad")

    @property
    def p_world_wrist(self) -> F64:
        """(3,) wrist landmark = origin of frame H [m]."""
        return np.asarray(self.params.p_world_wrist, dtype=float)

    def segment_lengths_m(self, finger: str) -> tuple[float, ...]:
        """Bone lengths of a finger [m]: (metacarpal, proximal, middle, distal); thumb without middle."""
        if finger not in _BUCHHOLZ:
            raise InputError(f"finger: {finger!r} is not one of {', '.join(FINGERS)}")
        return tuple(r * self.params.hand_length_m for r in _BUCHHOLZ[finger])

    def finger_radius_m(self, finger: str) -> float:
        """Proximal radius of a finger [m] (the garment radius of its BodyCapsule)."""
        return self.params.finger_radius_m[FINGERS.index(finger)]

    def _mcp_local(self) -> dict[str, F64]:
        """MCP joint centres (and thumb CMC) in frame H [m]."""
        p = self.params
        L, B, s = p.hand_length_m, p.hand_breadth_m, self.thumb_sign
        # Knuckle row: the straight middle finger ends at hand_length (a distal phalanx tip); the other
        # MCPs lie proximal by the difference of their metacarpal lengths (Buchholz et al. 1992).
        z_middle = L * (1.0 - sum(_BUCHHOLZ["middle"][1:]))
        # Knuckle pitch d: the index and little MCPs lie one radius inside the palm breadth; the middle
        # MCP is on the z_H axis (so z_H points from the wrist to it, as defined).
        r_index, r_little = p.finger_radius_m[1], p.finger_radius_m[4]
        d = (B - r_index - r_little) / 3
        xs = s * d * np.array([1.0, 0.0, -1.0, -2.0])
        out = {}
        for f, x in zip(FINGERS[1:], xs, strict=True):
            z = z_middle - L * (_BUCHHOLZ["middle"][0] - _BUCHHOLZ[f][0])
            out[f] = np.array([x, 0.0, z])
        # Thumb CMC at the radial base of the palm, slightly to the palm side.
        out["thumb"] = np.array([s * 0.25 * B, -0.25 * p.palm_thickness_m, 0.10 * L])
        return out

    def _links(self) -> list[Link]:
        p = self.params
        s = self.thumb_sign
        rgba = p.rgba
        mcps = self._mcp_local()
        R_world_hand = self.R_world_hand
        # Root: the hand frame H, with the palm, the wrist and a forearm stub.
        z_knuckles = float(np.mean([mcps[f][2] for f in FINGERS[1:]]))
        hx = p.hand_breadth_m / 2 - 0.35 * min(p.finger_radius_m[1:])
        hz = z_knuckles / 2
        x_palm = float(np.mean([mcps[f][0] for f in ("index", "little")]))
        geoms: list[Geom] = [
            Geom("palm", "box", (hx, p.palm_thickness_m / 2, hz), (x_palm, 0.0, hz), rgba=rgba),
            Geom("wrist", "sphere", (p.wrist_radius_m,), (0.0, 0.0, 0.0), rgba=rgba),
        ]
        if p.forearm_stub_length_m > 0:
            geoms.append(
                capsule_geom("forearm", (0, 0, -p.forearm_stub_length_m), (0, 0, 0), p.wrist_radius_m * 1.15, rgba)
            )
        if p.with_stand:
            p_end = np.array([0.0, 0.0, -p.forearm_stub_length_m])
            end_world = self.p_world_wrist + R_world_hand @ p_end
            if end_world[2] > p.floor_z_m:
                floor_local = R_world_hand.T @ (
                    np.array([end_world[0], end_world[1], p.floor_z_m]) - self.p_world_wrist
                )
                geoms.append(capsule_geom("stand", p_end, floor_local, 0.012, PROP_RGBA))
        palm_centre = (x_palm, 0.0, z_knuckles / 2)
        root = Link(
            "palm",
            None,
            np.asarray(p.p_world_wrist, dtype=float),
            R_world_hand,
            geoms=tuple(geoms),
            sites={
                "wrist": (0.0, 0.0, 0.0),
                "palm_centre": palm_centre,
                "forearm_end": (0.0, 0.0, -p.forearm_stub_length_m),
            },
        )
        links = [root]
        extra = dict(zip(FINGERS, p.finger_flexion_deg, strict=True))
        closed = 1.0 - p.openness
        # Fingers: spread about y_H (dorsal normal), flexion about the finger's x axis (towards the palm).
        spread_index = {"index": 1.0, "middle": 0.0, "ring": -1.0, "little": -2.0}
        fist = _FIST_FLEXION_DEG["finger"]
        for f in FINGERS[1:]:
            _, lp, lm, ld = self.segment_lengths_m(f)
            r0 = p.finger_radius_m[FINGERS.index(f)]
            r1 = r0 * (1 + p.distal_taper) / 2
            r2 = r0 * p.distal_taper
            flex = [math.radians(closed * fist[k] + extra[f]) for k in range(3)]
            spread = math.radians(s * spread_index[f] * p.spread_deg)
            links.append(
                Link(
                    f"{f}_proximal",
                    "palm",
                    mcps[f],
                    rot_y(spread) @ rot_x(flex[0]),
                    geoms=(capsule_geom(f"{f}_proximal", (0, 0, 0), (0, 0, lp), r0, rgba),),
                    sites={f"{f}_mcp": (0.0, 0.0, 0.0)},
                )
            )
            links.append(
                Link(
                    f"{f}_middle",
                    f"{f}_proximal",
                    np.array([0.0, 0.0, lp]),
                    rot_x(flex[1]),
                    geoms=(capsule_geom(f"{f}_middle", (0, 0, 0), (0, 0, lm), r1, rgba),),
                    sites={f"{f}_pip": (0.0, 0.0, 0.0)},
                )
            )
            links.append(
                Link(
                    f"{f}_distal",
                    f"{f}_middle",
                    np.array([0.0, 0.0, lm]),
                    rot_x(flex[2]),
                    geoms=(capsule_geom(f"{f}_distal", (0, 0, 0), (0, 0, max(ld - r2, 1e-4)), r2, rgba),),
                    sites={f"{f}_dip": (0.0, 0.0, 0.0), f"{f}_tip": (0.0, 0.0, ld)},
                )
            )
        # Thumb: abducted in the palm plane, rotated out of it towards the palm; flexes towards the
        # little finger (about its own y axis, its nail facing sideways).
        lmc, lpp, ldp = self.segment_lengths_m("thumb")
        r0 = p.finger_radius_m[0]
        r2 = r0 * p.distal_taper
        tf = _FIST_FLEXION_DEG["thumb"]
        flex_t = [math.radians(closed * tf[k] + extra["thumb"]) for k in range(2)]
        R_cmc = rot_y(s * math.radians(p.thumb_abduction_deg)) @ rot_x(math.radians(p.thumb_palmar_deg))
        links += [
            Link(
                "thumb_metacarpal",
                "palm",
                mcps["thumb"],
                R_cmc,
                geoms=(capsule_geom("thumb_metacarpal", (0, 0, 0), (0, 0, lmc), r0 * 1.2, rgba),),
                sites={"thumb_cmc": (0.0, 0.0, 0.0)},
            ),
            Link(
                "thumb_proximal",
                "thumb_metacarpal",
                np.array([0.0, 0.0, lmc]),
                rot_y(-s * flex_t[0]),
                geoms=(capsule_geom("thumb_proximal", (0, 0, 0), (0, 0, lpp), r0, rgba),),
                sites={"thumb_mcp": (0.0, 0.0, 0.0)},
            ),
            Link(
                "thumb_distal",
                "thumb_proximal",
                np.array([0.0, 0.0, lpp]),
                rot_y(-s * flex_t[1]),
                geoms=(capsule_geom("thumb_distal", (0, 0, 0), (0, 0, max(ldp - r2, 1e-4)), r2, rgba),),
                sites={"thumb_ip": (0.0, 0.0, 0.0), "thumb_tip": (0.0, 0.0, ldp)},
            ),
        ]
        return links

    # ------------------------------------------------------------------ read-outs
    @cached_property
    def points(self) -> dict[str, F64]:
        """All named points in the world [m]: the 21 landmarks plus ``palm_centre``, ``forearm_end``."""
        return self.tree.site_positions()

    @cached_property
    def landmarks(self) -> dict[str, F64]:
        """The 21 landmarks (``HAND_LANDMARKS``) in the world, (3,) each [m]."""
        return {k: self.points[k] for k in HAND_LANDMARKS}

    @property
    def landmark_array(self) -> F64:
        """(21, 3) landmarks in MediaPipe order [m]."""
        return np.array([self.points[k] for k in HAND_LANDMARKS])

    def finger_capsules(self) -> dict[str, BodyCapsule]:
        """Per finger ``BodyCapsule(name, base=MCP, tip=fingertip, radius)`` for the garment mechanics.

        The thumb's base is its MCP joint. Straight fingers give a capsule along the finger; a flexed
        finger is approximated by the chord MCP -> tip (seed 000 assumes an open hand, §III-A).
        """
        pts = self.points
        return {
            f: BodyCapsule(f, tuple3(pts[f"{f}_mcp"]), tuple3(pts[f"{f}_tip"]), self.finger_radius_m(f))
            for f in FINGERS
        }

    @property
    def palm_width_m(self) -> float:
        """Palm breadth across the knuckles [m]."""
        return self.params.hand_breadth_m

    @property
    def palm_radius_m(self) -> float:
        """Radius of the circle with the perimeter of the palm's elliptic cross-section [m] (Ramanujan)."""
        a, b = self.params.hand_breadth_m / 2, self.params.palm_thickness_m / 2
        perimeter = math.pi * (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b)))
        return perimeter / (2 * math.pi)

    def palm_capsule(self) -> BodyCapsule:
        """The palm component ``l_1`` body part: base = wrist, tip = middle MCP, ``palm_radius_m``."""
        pts = self.points
        return BodyCapsule("palm", tuple3(pts["wrist"]), tuple3(pts["middle_mcp"]), self.palm_radius_m)

    def forearm_capsule(self) -> BodyCapsule:
        """The forearm stub: base = proximal end, tip = wrist."""
        pts = self.points
        r = self.params.wrist_radius_m * 1.15
        return BodyCapsule("forearm", tuple3(pts["forearm_end"]), tuple3(pts["wrist"]), r)

    def body_capsules(self) -> dict[str, BodyCapsule]:
        """Palm, forearm and the five finger capsules, keyed by name."""
        return {"palm": self.palm_capsule(), "forearm": self.forearm_capsule(), **self.finger_capsules()}

    def phalanx_capsules(self) -> list[BodyCapsule]:
        """Per-phalanx capsules in the world (as drawn in the MJCF), for silhouettes and collision checks.

        Each is ``BodyCapsule(name, base, tip, radius)`` with the segment end points of the drawn capsule
        (a distal phalanx ends one radius short of the fingertip landmark, so its surface ends there).
        """
        R, p = self.tree.link_poses()
        out = []
        for i, link in enumerate(self.tree.links):
            for g in link.geoms:
                if g.kind == "capsule" and g.to is not None and link.name != "palm":
                    a = p[0, i] + R[0, i] @ np.asarray(g.from_)
                    b = p[0, i] + R[0, i] @ np.asarray(g.to)
                    out.append(BodyCapsule(g.name, tuple3(a), tuple3(b), g.size[0]))
        return out

    def palm_box(self) -> tuple[F64, F64, F64]:
        """The palm box as ``(centre (3,), R_world_box (3, 3), half_sizes (3,))`` [m] in the world."""
        g = self.tree.links[0].geoms[0]
        R = self.R_world_hand
        return self.p_world_wrist + R @ np.asarray(g.from_), R, np.asarray(g.size, dtype=float)

    def mjcf(self, collisions: bool = True) -> str:
        """MJCF ``<body>`` of the rigid hand (no joints; sites named ``prefix + landmark``).

        Args:
            collisions: False makes the geoms visual only (see ``docs/humans.md``, Collisions).
        """
        return self.tree.mjcf(collisions=collisions)

    def skeleton(self) -> KinectSkeleton:
        """Kinect v2 read-out of the hand alone: Wrist, Hand, HandTip, Thumb of its side; rest not tracked."""
        pts = self.points
        side = "Left" if self.params.side == "left" else "Right"
        joints = {
            f"Wrist{side}": pts["wrist"],
            f"Hand{side}": pts["palm_centre"],
            f"HandTip{side}": pts["middle_tip"],
            f"Thumb{side}": pts["thumb_tip"],
        }
        return KinectSkeleton.from_partial(joints, {k: TrackingState.TRACKED for k in joints})

    def quat_world_hand(self) -> F64:
        """(4,) orientation of frame H as a quaternion (w, x, y, z)."""
        return quat_from_matrix(self.R_world_hand)

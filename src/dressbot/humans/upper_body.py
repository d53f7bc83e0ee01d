"""Articulated upper body for user modelling and jacket dressing (seed 003, §III-A and §IV).

Seed 003 labels eight upper-body parts - left/right (L/R) shoulder, upper arm, forearm and hand - seen
by a top-view depth camera on Baxter's head, while the user moves both arms freely; a user with a right
arm limitation is modelled by narrowed joint ranges. This model has torso, head, shoulders, upper arms,
forearms and hands; per arm shoulder flexion/abduction/rotation, elbow flexion and an optional wrist
flexion (:mod:`dressbot.humans.arm`), several body sizes, and optional clothing colours for the eight
parts (:data:`PART_COLOURS`) so rendered RGB images can be segmented into ground-truth labels.

``joint_positions(q)`` is a vectorised forward kinematics: pass a batch ``(n, n_joints)`` to pose
thousands of bodies at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.checks import check_array, check_in_range
from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.core.rng import make_rng
from dressbot.core.transforms import matrix_from_quat, rot_z
from dressbot.humans._common import F64, RGBA, SHIRT_RGBA, SIDES, SKIN_RGBA, JointSpaceMixin, Vec3, check_side, tuple3
from dressbot.humans._tree import KinematicTree, Link
from dressbot.humans._trunk import trunk_link
from dressbot.humans.anthropometry import BodySize, body_size
from dressbot.humans.arm import ARM_JOINTS, ArmRanges, arm_links, hand_radius_m
from dressbot.humans.skeleton import KinectSkeleton, skeleton_from_points

#: The eight labelled upper-body parts of seed 003 (§III-A), in label order 0..7.
BODY_PARTS: tuple[str, ...] = (
    "left_shoulder",
    "right_shoulder",
    "left_upper_arm",
    "right_upper_arm",
    "left_forearm",
    "right_forearm",
    "left_hand",
    "right_hand",
)

#: Clothing colours of the eight parts [rgba]: saturated hues spread around the colour wheel so that any
#: two differ by more than 40 CIE76 Delta-E in L*a*b* (checked in the tests).
PART_COLOURS: dict[str, RGBA] = {
    "left_shoulder": (0.90, 0.10, 0.10, 1.0),  # red
    "right_shoulder": (0.10, 0.65, 0.15, 1.0),  # green
    "left_upper_arm": (0.10, 0.20, 0.90, 1.0),  # blue
    "right_upper_arm": (0.95, 0.90, 0.10, 1.0),  # yellow
    "left_forearm": (0.90, 0.20, 0.85, 1.0),  # magenta
    "right_forearm": (0.10, 0.85, 0.90, 1.0),  # cyan
    "left_hand": (1.00, 0.55, 0.00, 1.0),  # orange
    "right_hand": (0.45, 0.25, 0.05, 1.0),  # brown
}
#: Torso and head colours in the labelling outfit (neither is one of the eight labels; seed 003 filters
#: the head out).
TORSO_LABEL_RGBA: RGBA = (0.35, 0.35, 0.35, 1.0)


@dataclass(frozen=True)
class UpperBodyParams:
    """Size, placement, joint ranges and colours of the upper body.

    Attributes:
        size: :class:`BodySize` or a preset name (``female_5th``, ``male_50th``, ``male_95th``).
        p_world_base: SpineBase (pelvis centre) in the world [m]; default a seated user whose shoulder
            line is 0.55 m in front of a robot at the origin and ~1.05 m above the floor, below Baxter's
            head (top-view) camera.
        yaw_rad: heading of the body's forward axis in the world [rad]; default 0: the user faces +x,
            away from the robot: "The robot holds the sleeveless jacket behind the user" (seed 003 §III-C).
        left_arm, right_arm: joint ranges (narrow them for a limitation, see ``ArmRanges.limited``).
        with_wrist: include the wrist flexion joints.
        label_colours: dress the eight parts in :data:`PART_COLOURS` (else shirt/skin colours).
    """

    size: BodySize | str = "male_50th"
    p_world_base: Vec3 = (0.55, 0.0, 0.545)
    yaw_rad: float = 0.0
    left_arm: ArmRanges = field(default_factory=ArmRanges)
    right_arm: ArmRanges = field(default_factory=ArmRanges)
    with_wrist: bool = True
    label_colours: bool = False

    def __post_init__(self) -> None:
        body_size(self.size)
        check_array(self.p_world_base, "UpperBodyParams.p_world_base", shape=(3,))

    @property
    def body(self) -> BodySize:
        """The resolved :class:`BodySize`."""
        return body_size(self.size)

    def ranges(self, side: str) -> ArmRanges:
        return self.left_arm if check_side(side) == "left" else self.right_arm


#: Maxima of the limited right arm of :func:`right_arm_limitation` (seed 003 §IV-B scenario) [deg].
LIMITED_ABDUCTION_MAX_DEG = 60.0
LIMITED_FLEXION_MAX_DEG = 70.0


def right_arm_limitation(
    abduction_max_deg: float = LIMITED_ABDUCTION_MAX_DEG, flexion_max_deg: float = LIMITED_FLEXION_MAX_DEG
) -> UpperBodyParams:
    """Upper body with the right arm's abduction and flexion maxima reduced (seed 003 §IV-B scenario)."""
    return UpperBodyParams(
        right_arm=ArmRanges().limited(shoulder_abduction_max=abduction_max_deg, shoulder_flexion_max=flexion_max_deg)
    )


def right_arm_limitation_level(level: float, params: UpperBodyParams | None = None) -> UpperBodyParams:
    """``params`` with a right-arm limitation of severity ``level`` in [0, 1].

    The upper limits of the right shoulder's flexion and abduction move linearly from their values in
    ``params`` (level 0: unchanged) to the maxima of :func:`right_arm_limitation` (level 1:
    :data:`LIMITED_FLEXION_MAX_DEG`, :data:`LIMITED_ABDUCTION_MAX_DEG`); a limit only narrows a range.

    Args:
        level: severity [-], 0 = healthy, 1 = the seed 003 limitation.
        params: the healthy body (default ``UpperBodyParams()``).
    """
    lv = check_in_range(level, "level", 0.0, 1.0)
    p = params if params is not None else UpperBodyParams()
    r = p.right_arm
    limits: dict[str, float] = {}
    ends_deg = {"shoulder_flexion": LIMITED_FLEXION_MAX_DEG, "shoulder_abduction": LIMITED_ABDUCTION_MAX_DEG}
    for joint, end_deg in ends_deg.items():
        hi_deg = math.degrees(r.get(joint)[1])
        limits[f"{joint}_max"] = hi_deg + lv * (min(end_deg, hi_deg) - hi_deg)
    return replace(p, right_arm=r.limited(**limits))


class PosedGeoms(NamedTuple):
    """The body's drawn primitives (its MJCF geoms) in the world frame for a batch of poses.

    Attributes:
        names: (G,) geom names without the prefix (``torso``, ``left_upper_arm``, ...).
        kinds: (G,) ``"capsule"``, ``"sphere"``, ``"box"`` (or ``"cylinder"``).
        size_m: (G, 3) radius in column 0 (capsule, sphere, cylinder) or box half sizes [m].
        a_m, b_m: (n, G, 3) end points of capsules and cylinders (``a`` = MJCF ``fromto`` start); both
            equal the centre for spheres and boxes [m].
        p_m: (n, G, 3) centres [m].
        R: (n, G, 3, 3) orientations (geom frame in the world; boxes: columns = half-size axes).
    """

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    size_m: F64
    a_m: F64
    b_m: F64
    p_m: F64
    R: F64


def _colours(label: bool, skin: RGBA) -> dict[str, RGBA]:
    if label:
        out = dict(PART_COLOURS)
        out.update(torso=TORSO_LABEL_RGBA, head=skin, pelvis=TORSO_LABEL_RGBA)
        return out
    out = {p: SHIRT_RGBA for p in BODY_PARTS}
    out.update(left_hand=skin, right_hand=skin, torso=SHIRT_RGBA, head=skin, pelvis=SHIRT_RGBA)
    return out


class UpperBody(JointSpaceMixin):
    """A posable upper body: vectorised FK, capsules, random poses, skeleton and MJCF.

    Args:
        params: :class:`UpperBodyParams`.
        prefix: MJCF name prefix (default ``"ub_"``); MJCF joint names are ``prefix + joint_name``.

    Joint vector ``q`` [rad] follows :attr:`joint_names`: per side (left, then right) shoulder flexion,
    abduction, rotation, elbow flexion and (if ``with_wrist``) wrist flexion.
    """

    def __init__(self, params: UpperBodyParams | None = None, prefix: str = "ub_") -> None:
        self.params = params if params is not None else UpperBodyParams()
        self.prefix = prefix
        self.size = self.params.body
        self.tree = KinematicTree(self._links(), prefix)
        self.joint_names: tuple[str, ...] = self.tree.joint_names
        self._ranges = self.tree.joint_ranges()
        self._fk_sites = {
            f"{side}_{k}": self.tree.site_index(f"{side}_{k}")
            for side in SIDES
            for k in ("shoulder", "elbow", "wrist", "hand")
        }

    def _links(self) -> list[Link]:
        p = self.params
        colours = _colours(p.label_colours, SKIN_RGBA)
        R = rot_z(p.yaw_rad)
        links = [trunk_link("torso", np.asarray(p.p_world_base, dtype=float), R, self.size, colours)]
        for side in SIDES:
            s = 1.0 if side == "left" else -1.0
            shoulder = np.array([0.0, s * self.size.shoulder_width_m / 2, self.size.trunk_length_m])
            links += arm_links(side, "torso", shoulder, self.size, p.ranges(side), colours, p.with_wrist)
        return links

    # ------------------------------------------------------------------ joint space
    def neutral_q(self) -> F64:
        """Arms hanging (all zeros), clipped into the ranges."""
        return np.clip(np.zeros(self.n_joints), self._ranges[:, 0], self._ranges[:, 1])

    def q_from_dict(self, angles_rad: Mapping[str, float]) -> F64:
        """Joint vector from ``{joint_name: angle}`` (unprefixed names; missing joints take neutral)."""
        q = self.neutral_q()
        for name, v in angles_rad.items():
            if name not in self.joint_names:
                raise InputError(f"angles_rad: {name!r} is not one of {', '.join(self.joint_names)}")
            q[self.joint_names.index(name)] = float(v)
        return q

    def qpos_dict(self, q: ArrayLike) -> dict[str, float]:
        """``{mjcf joint name: value}`` for ``world.set_joint_positions`` (q: (n_joints,) [rad])."""
        qv = check_array(q, "q", shape=(self.n_joints,))
        return {self.prefix + j: float(v) for j, v in zip(self.joint_names, qv, strict=True)}

    def within_ranges(self, q: ArrayLike) -> np.ndarray:
        """Boolean (n,) (or scalar for one q): every joint inside its range."""
        qa = np.asarray(q, dtype=float)
        ok = (qa >= self._ranges[:, 0] - 1e-12) & (qa <= self._ranges[:, 1] + 1e-12)
        return np.all(ok, axis=-1)

    def sample_q(self, rng: np.random.Generator | int, n: int | None = None) -> F64:
        """Uniformly random joint vectors within the (narrowed) ranges.

        Args:
            rng: a ``np.random.Generator`` (or a seed).
            n: number of vectors; ``None`` returns one (n_joints,) vector.

        Returns:
            (n_joints,) or (n, n_joints) [rad].
        """
        g = make_rng(rng)
        lo, hi = self._ranges[:, 0], self._ranges[:, 1]
        size = (self.n_joints,) if n is None else (int(n), self.n_joints)
        return lo + (hi - lo) * g.random(size)

    def arm_in_trunk(self, q: ArrayLike) -> np.ndarray:
        """Boolean (n,) (or scalar): an elbow, wrist or hand centre lies inside the drawn torso box.

        Use it to reject random poses that pass an arm through the body (human geoms do not collide with
        each other in MuJoCo). Arms hanging at the sides touch the torso but are not inside it.
        """
        qa = np.asarray(q, dtype=float)
        pts = self.tree.site_array(qa)
        R = rot_z(self.params.yaw_rad)
        rel = (pts - np.asarray(self.params.p_world_base, dtype=float)) @ R  # body frame B, (n, s, 3)
        sz = self.size
        names = [f"{side}_{k}" for side in SIDES for k in ("elbow", "wrist", "hand")]
        idx = [self.tree.site_index(n) for n in names]
        p = rel[:, idx]
        inside = (
            (np.abs(p[..., 0]) < sz.chest_depth_m / 2)
            & (np.abs(p[..., 1]) < sz.chest_width_m / 2)
            & (p[..., 2] > -0.1 * sz.stature_m / 1.755)
            & (p[..., 2] < sz.trunk_length_m)
        )
        out = np.any(inside, axis=-1)
        return out[0] if qa.ndim == 1 else out

    # ------------------------------------------------------------------ kinematics
    def joint_positions(self, q: ArrayLike | None = None) -> dict[str, F64]:
        """Vectorised FK of the arm joints: ``{side}_{shoulder|elbow|wrist|hand}`` in the world [m].

        Args:
            q: (n_joints,) or (n, n_joints) [rad]; ``None`` = neutral.

        Returns:
            (3,) per key for one q, (n, 3) for a batch. ``hand`` is the hand centre.
        """
        pts = self.tree.site_array(self.neutral_q() if q is None else q)
        single = q is None or np.ndim(q) == 1
        return {k: (pts[0, i] if single else pts[:, i]) for k, i in self._fk_sites.items()}

    def points(self, q: ArrayLike | None = None) -> dict[str, F64]:
        """All named points (trunk, hips, arm joints, fingertips, thumbs) in the world [m]."""
        return self.tree.site_positions(self.neutral_q() if q is None else q)

    def arm_capsules(self, side: str, q: ArrayLike | None = None) -> dict[str, BodyCapsule]:
        """Jacket mechanics capsules of one arm for a single ``q`` (base proximal, tip distal).

        ``shoulder`` (inner shoulder -> shoulder joint), ``upper_arm`` (shoulder -> elbow), ``forearm``
        (elbow -> wrist), ``hand`` (wrist -> fingertip); names ``{side}_{part}``.
        """
        check_side(side)
        if q is not None and np.ndim(q) != 1:
            raise InputError("q: arm_capsules takes one joint vector (n_joints,)")
        pts = self.points(q)
        R_world_body = rot_z(self.params.yaw_rad)
        inner = pts[f"{side}_shoulder"] - R_world_body @ np.array(
            [0.0, (1 if side == "left" else -1) * 0.65 * self.size.shoulder_width_m / 2, 0.0]
        )
        sz = self.size

        def cap(part: str, a: F64, b: F64, r: float) -> BodyCapsule:
            return BodyCapsule(f"{side}_{part}", tuple3(a), tuple3(b), r)

        return {
            "shoulder": cap("shoulder", inner, pts[f"{side}_shoulder"], sz.shoulder_radius_m),
            "upper_arm": cap("upper_arm", pts[f"{side}_shoulder"], pts[f"{side}_elbow"], sz.upper_arm_radius_m),
            "forearm": cap("forearm", pts[f"{side}_elbow"], pts[f"{side}_wrist"], sz.forearm_radius_m),
            "hand": cap("hand", pts[f"{side}_wrist"], pts[f"{side}_fingertip"], hand_radius_m(sz)),
        }

    def part_capsule_batch(self, q: ArrayLike) -> dict[str, tuple[F64, F64, float]]:
        """Vectorised capsules of the eight parts: ``part -> (a (n, 3), b (n, 3), radius_m)``.

        Same geometry as :meth:`arm_capsules` (a = proximal end) for a batch ``q`` (n, n_joints), for
        ray casting thousands of poses without MuJoCo. Keys are :data:`BODY_PARTS`.
        """
        Q = np.atleast_2d(np.asarray(q, dtype=float))
        pts = self.tree.site_array(Q)
        col = self.tree.site_index
        R = rot_z(self.params.yaw_rad)
        sz = self.size
        out: dict[str, tuple[F64, F64, float]] = {}
        for side in SIDES:
            sh = pts[:, col(f"{side}_shoulder")]
            el, wr, tip = (pts[:, col(f"{side}_{k}")] for k in ("elbow", "wrist", "fingertip"))
            sgn = 1.0 if side == "left" else -1.0
            inner = sh - R @ np.array([0.0, sgn * 0.65 * sz.shoulder_width_m / 2, 0.0])
            out[f"{side}_shoulder"] = (inner, sh, sz.shoulder_radius_m)
            out[f"{side}_upper_arm"] = (sh, el, sz.upper_arm_radius_m)
            out[f"{side}_forearm"] = (el, wr, sz.forearm_radius_m)
            out[f"{side}_hand"] = (wr, tip, hand_radius_m(sz))
        return {k: out[k] for k in BODY_PARTS}

    def part_centres(self, q: ArrayLike) -> F64:
        """(n, 8, 3) midpoints of the eight part capsules in :data:`BODY_PARTS` order [m].

        Seed 003 takes the mean point of each labelled part as its "joint"; for a uniformly visible
        capsule that is near its axis midpoint (top-view occlusion shifts the real mean).
        """
        caps = self.part_capsule_batch(q)
        return np.stack([0.5 * (caps[k][0] + caps[k][1]) for k in BODY_PARTS], axis=1)

    def body_capsules(self, q: ArrayLike | None = None) -> dict[str, BodyCapsule]:
        """All eight part capsules keyed ``{side}_{part}``."""
        return {c.name: c for side in SIDES for c in self.arm_capsules(side, q).values()}

    def posed_geoms(self, q: ArrayLike | None = None) -> PosedGeoms:
        """All drawn primitives (the geoms of :meth:`mjcf`) in the world frame, for ray casting.

        Args:
            q: (n_joints,) or (n, n_joints) [rad]; ``None`` = neutral.

        Returns:
            :class:`PosedGeoms` with a leading batch axis n (1 for a single q); equal to MuJoCo's
            ``geom_xpos`` / ``geom_xmat`` of the compiled :meth:`mjcf` at the same ``qpos``.
        """
        Q = np.atleast_2d(np.asarray(self.neutral_q() if q is None else q, dtype=float))
        R_links, p_links = self.tree.link_poses(Q)
        names, kinds, sizes, a_l, b_l, R_l = [], [], [], [], [], []
        for i, link in enumerate(self.tree.links):
            Ri, pi = R_links[:, i], p_links[:, i]
            for g in link.geoms:
                a = pi + Ri @ np.asarray(g.from_, dtype=float)
                b = a if g.to is None else pi + Ri @ np.asarray(g.to, dtype=float)
                if g.kind in ("capsule", "cylinder"):
                    # MuJoCo's fromto frame: z along the axis (only its z column is defined uniquely)
                    z = (b - a) / np.linalg.norm(b - a, axis=-1, keepdims=True)
                    x = np.cross(np.array([0.0, 0.0, 1.0]), z)
                    x = np.where(np.linalg.norm(x, axis=-1, keepdims=True) < 1e-9, np.array([1.0, 0.0, 0.0]), x)
                    x /= np.linalg.norm(x, axis=-1, keepdims=True)
                    Rg = np.stack([x, np.cross(z, x), z], axis=-1)
                else:
                    Rq = np.eye(3) if g.quat is None else matrix_from_quat(np.asarray(g.quat, dtype=float))
                    Rg = Ri @ Rq
                size = np.zeros(3)
                size[: len(g.size)] = g.size
                names.append(g.name)
                kinds.append(g.kind)
                sizes.append(size)
                a_l.append(a)
                b_l.append(b)
                R_l.append(Rg)
        A = np.stack(a_l, axis=1)
        B = np.stack(b_l, axis=1)
        return PosedGeoms(tuple(names), tuple(kinds), np.array(sizes), A, B, 0.5 * (A + B), np.stack(R_l, axis=1))

    def q_from_arm_angles(self, left_rad: ArrayLike, right_rad: ArrayLike) -> F64:
        """Joint vectors from four angles per arm: elevation, plane of elevation, humeral rotation, elbow.

        The angles (per arm, [rad]) are the top-view data's description of an arm pose (seed 003 Motions
        A-D): ``elevation`` of the upper arm from hanging (0) towards horizontal (pi/2); ``plane`` of the
        arm from straight forward (0) towards the arm's own side (positive outwards), so the upper-arm
        direction in the body frame is ``(sin e cos h, +-sin e sin h, -cos e)``; ``rotation`` tilts the
        plane of elbow flexion about the upper arm, from the plane containing the upper arm and its
        forward-up normal ``(cos e cos h, +-cos e sin h, sin e)`` (0); positive is internal rotation
        (a bent forearm swings towards the midline), as this model's ``shoulder_rotation``; ``elbow``
        flexion (0 = straight). The map gives the same upper-arm and forearm directions through this
        model's flexion -> abduction -> rotation chain (exact; checked by FK in the tests); wrist
        flexion is 0. The result is not clipped to the joint ranges (see :meth:`clip_q`).

        Args:
            left_rad, right_rad: (4,) or (n, 4) angles of each arm [rad].

        Returns:
            (n_joints,) for (4,) inputs, else (n, n_joints) [rad].
        """
        L = np.asarray(left_rad, dtype=float)
        single = L.ndim == 1
        angles = {"left": np.atleast_2d(L), "right": np.atleast_2d(np.asarray(right_rad, dtype=float))}
        n = angles["left"].shape[0]
        for side, v in angles.items():
            if v.shape != (n, 4):
                raise InputError(f"{side}_rad: expected shape (4,) or ({n}, 4), got {v.shape}")
        q = np.zeros((n, self.n_joints))
        for side in SIDES:
            s = 1.0 if side == "left" else -1.0
            e, h, r, el = angles[side].T
            d_up = np.stack([np.sin(e) * np.cos(h), s * np.sin(e) * np.sin(h), -np.cos(e)], axis=1)
            fwd = np.stack([np.cos(e) * np.cos(h), s * np.cos(e) * np.sin(h), np.sin(e)], axis=1)
            lat = np.cross(d_up, fwd)
            n_flex = np.cos(r)[:, None] * fwd + s * np.sin(r)[:, None] * lat
            # flexion about y_B, then abduction: d = (cos a sin f, s sin a, -cos a cos f)
            abd = np.arcsin(np.clip(s * d_up[:, 1], -1.0, 1.0))
            flex = np.arctan2(d_up[:, 0], -d_up[:, 2])
            cols = {k: self.joint_names.index(f"{side}_{k}") for k in ARM_JOINTS if f"{side}_{k}" in self.joint_names}
            q[:, cols["shoulder_flexion"]] = flex
            q[:, cols["shoulder_abduction"]] = abd
            # humeral rotation: angle from the link's x axis (at zero rotation) to the flexion normal
            R_b = self._upper_arm_rotation_body(side, q)
            x0, y0 = R_b[:, :, 0], R_b[:, :, 1]
            q[:, cols["shoulder_rotation"]] = np.arctan2(
                s * np.einsum("ij,ij->i", n_flex, y0), np.einsum("ij,ij->i", n_flex, x0)
            )
            q[:, cols["elbow_flexion"]] = el
        return q[0] if single else q

    def _upper_arm_rotation_body(self, side: str, q: F64) -> F64:
        """(n, 3, 3) orientation of the ``{side}_upper_arm`` link in the body frame B for joint vectors q."""
        R_links, _ = self.tree.link_poses(q)
        R_wb = rot_z(self.params.yaw_rad)
        out: F64 = np.einsum("ji,njk->nik", R_wb, R_links[:, self.tree.link_index(f"{side}_upper_arm")])
        return out

    def clip_q(self, q: ArrayLike) -> F64:
        """Joint vector(s) (n_joints,) or (n, n_joints) clipped into the (narrowed) ranges [rad]."""
        out: F64 = np.clip(np.asarray(q, dtype=float), self._ranges[:, 0], self._ranges[:, 1])
        return out

    def skeleton(self, q: ArrayLike | None = None) -> KinectSkeleton:
        """Kinect v2 read-out: trunk and arms TRACKED, hips INFERRED, legs NOT_TRACKED (NaN)."""
        if q is not None and np.ndim(q) != 1:
            raise InputError("q: skeleton takes one joint vector (n_joints,)")
        return skeleton_from_points(self.points(q), inferred=("left_hip", "right_hip"))

    def mjcf(self, collisions: bool = True) -> str:
        """MJCF ``<body>`` with hinge joints ``prefix + joint_name`` and their (narrowed) ranges.

        Args:
            collisions: False makes the geoms visual only (see ``docs/humans.md``, Collisions).
        """
        return self.tree.mjcf(collisions=collisions)

"""Seated user on a wheeled platform for shoe dressing (seed 002, §II-A and §II-C3..C5).

The seed 002 user sits on a wheeled platform in front of a WAM robot, points at shoes on a low platform
(the pointing line runs from the elbow through the wrist, eq. (1)) and extends the right leg towards the
robot to be dressed (posture recognition compares the ankle with the knee, §II-C5); the robot tracks the
foot and the knee-ankle axis. This model has pelvis, hips, knees, ankles, feet, trunk, head and two
articulated arms (:mod:`dressbot.humans.arm`).

Leg joints (leg link frame at zero: z down the straight leg, x forward; the seated rest pose is hip
flexion 90 deg, knee flexion 90 deg, ankle 0):

* ``{side}_hip_flexion``: positive raises the thigh forwards (0 = standing straight);
* ``{side}_hip_abduction``: positive moves the knee away from the midline;
* ``{side}_knee_flexion``: 0 = straight knee, positive bends it;
* ``{side}_ankle_dorsiflexion``: positive lifts the toes.

Default ranges [deg] (AAOS normal adult ranges, Greene & Heckman 1994): hip flexion -30..120,
abduction -30..45, knee 0..135, ankle -50 (plantarflexion)..20 (dorsiflexion). Optional slide joints
``platform_forward`` / ``platform_lateral`` move the whole wheeled platform.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.checks import check_array, check_in_range
from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.core.rng import make_rng
from dressbot.core.transforms import rot_x, rot_y, rot_z
from dressbot.humans._common import (
    F64,
    PROP_RGBA,
    RGBA,
    SHIRT_RGBA,
    SIDES,
    SKIN_RGBA,
    TROUSERS_RGBA,
    JointSpaceMixin,
    Vec3,
    check_side,
    lateral_sign,
    tuple3,
    unit,
)
from dressbot.humans._tree import Geom, Joint, KinematicTree, Link, capsule_geom
from dressbot.humans._trunk import trunk_link
from dressbot.humans.anthropometry import BodySize, body_size
from dressbot.humans.arm import ArmRanges, arm_links
from dressbot.humans.skeleton import KinectSkeleton, skeleton_from_points

LEG_JOINTS: tuple[str, ...] = ("hip_flexion", "hip_abduction", "knee_flexion", "ankle_dorsiflexion")


def _deg(lo: float, hi: float) -> tuple[float, float]:
    return (math.radians(lo), math.radians(hi))


@dataclass(frozen=True)
class LegRanges:
    """Joint ranges of one leg, (lower, upper) [rad]; defaults are AAOS normal ranges."""

    hip_flexion_rad: tuple[float, float] = _deg(-30.0, 120.0)
    hip_abduction_rad: tuple[float, float] = _deg(-30.0, 45.0)
    knee_flexion_rad: tuple[float, float] = _deg(0.0, 135.0)
    ankle_dorsiflexion_rad: tuple[float, float] = _deg(-50.0, 20.0)


@dataclass(frozen=True)
class SeatedUserParams:
    """Size, placement and mobility of the seated user.

    Attributes:
        size: :class:`BodySize` or a preset name.
        p_world_seat: floor point under the front-centre of the seat [m]; default 1.0 m in front of a
            robot at the origin.
        yaw_rad: heading of the user's forward axis [rad]; default pi (facing -x, towards the robot).
        seat_height_m: seat surface height above the floor [m]; ``None`` = the height at which the
            feet rest flat on the floor in the rest pose (shank + ankle height - hip offset).
        hip_above_seat_m: hip joint centres above the seat surface [m] (~ ischial tuberosity offset).
        trunk_recline_deg: backwards tilt of the trunk from vertical [deg].
        left_arm, right_arm: arm joint ranges; left_leg, right_leg: leg joint ranges.
        extended_knee_deg / withdrawn_knee_deg: knee flexion of a fully extended / withdrawn leg for
            :meth:`SeatedUser.extend_leg` [deg]; extended_hip_deg / withdrawn_hip_deg likewise for the hip.
        movable_platform: add slide joints ``platform_forward`` and ``platform_lateral`` (+-1 m).
        with_platform: draw the seat, backrest and wheeled base.
    """

    size: BodySize | str = "male_50th"
    p_world_seat: Vec3 = (1.0, 0.0, 0.0)
    yaw_rad: float = math.pi
    seat_height_m: float | None = None
    hip_above_seat_m: float = 0.09
    trunk_recline_deg: float = 5.0
    left_arm: ArmRanges = field(default_factory=ArmRanges)
    right_arm: ArmRanges = field(default_factory=ArmRanges)
    left_leg: LegRanges = field(default_factory=LegRanges)
    right_leg: LegRanges = field(default_factory=LegRanges)
    extended_knee_deg: float = 40.0
    withdrawn_knee_deg: float = 100.0
    extended_hip_deg: float = 85.0
    withdrawn_hip_deg: float = 90.0
    movable_platform: bool = False
    with_platform: bool = True

    def __post_init__(self) -> None:
        body_size(self.size)
        check_array(self.p_world_seat, "SeatedUserParams.p_world_seat", shape=(3,))
        check_in_range(self.trunk_recline_deg, "SeatedUserParams.trunk_recline_deg", -20.0, 45.0)

    @property
    def body(self) -> BodySize:
        return body_size(self.size)


class PointingPose(NamedTuple):
    """Result of :meth:`SeatedUser.arm_pose_pointing_at`.

    Attributes:
        q: (n_joints,) full joint vector with the arm posed [rad].
        p_elbow, p_wrist: (3,) world positions [m]; the pointing ray is elbow -> wrist (seed 002 eq. (1)).
        aim_error_rad: angle between the achieved ray and the requested (biased) direction [rad]; > 0 only
            when joint limits clipped the pose.
    """

    q: F64
    p_elbow: F64
    p_wrist: F64
    aim_error_rad: float


@dataclass(frozen=True)
class PointingHabit:
    """How one user points (seed 002 §III-A): a consistent angular bias plus small trial-to-trial noise.

    Seed 002 reports that users point consistently but differently, with a close-to-linear relation
    between the user's and the correct pointing angle (eq. (8)); its calibration corrects the bias
    (accuracy), not the scatter (precision). The paper gives no values: the defaults (no bias, 2 deg
    scatter) are a choice; draw per-user biases in an experiment and state them.

    Attributes:
        azimuth_bias_rad, elevation_bias_rad: constant offsets of the elbow -> wrist ray [rad].
        azimuth_noise_rad, elevation_noise_rad: standard deviations of per-gesture Gaussian noise [rad].
        upper_arm_droop_rad: see :meth:`SeatedUser.arm_pose_pointing_at`.
    """

    azimuth_bias_rad: float = 0.0
    elevation_bias_rad: float = 0.0
    azimuth_noise_rad: float = math.radians(2.0)
    elevation_noise_rad: float = math.radians(2.0)
    upper_arm_droop_rad: float = math.radians(15.0)

    def point(
        self,
        user: SeatedUser,
        target: ArrayLike,
        rng: np.random.Generator | int,
        side: str = "right",
        q: ArrayLike | None = None,
    ) -> PointingPose:
        """One pointing gesture at ``target`` (3,) [m]: bias plus noise drawn from ``rng``."""
        g = make_rng(rng)
        az = self.azimuth_bias_rad + self.azimuth_noise_rad * float(g.standard_normal())
        el = self.elevation_bias_rad + self.elevation_noise_rad * float(g.standard_normal())
        return user.arm_pose_pointing_at(
            target, side, q=q, azimuth_bias_rad=az, elevation_bias_rad=el, upper_arm_droop_rad=self.upper_arm_droop_rad
        )


class SeatedUser(JointSpaceMixin):
    """A posable seated user: FK, leg extension, pointing, foot capsules, skeleton and MJCF.

    Args:
        params: :class:`SeatedUserParams`.
        prefix: MJCF name prefix (default ``"user_"``).
    """

    def __init__(self, params: SeatedUserParams | None = None, prefix: str = "user_") -> None:
        self.params = params if params is not None else SeatedUserParams()
        self.prefix = prefix
        self.size = self.params.body
        self.tree = KinematicTree(self._links(), prefix)
        self.joint_names: tuple[str, ...] = self.tree.joint_names
        self._ranges = self.tree.joint_ranges()

    # ------------------------------------------------------------------ construction
    @property
    def seat_height_m(self) -> float:
        """Seat surface height above the floor [m]."""
        p = self.params
        if p.seat_height_m is not None:
            return p.seat_height_m
        return self.size.shank_length_m + self.size.ankle_height_m - p.hip_above_seat_m

    @property
    def R_world_platform(self) -> F64:
        return rot_z(self.params.yaw_rad)

    def _x_hip(self) -> float:
        """SpineBase x in the platform frame: a thigh length behind the seat front, less a knee clearance."""
        return -(self.size.thigh_length_m - 0.06 * self.size.stature_m / 1.755)

    def _platform_geoms(self) -> tuple[Geom, ...]:
        sz = self.size
        h = self.seat_height_m
        depth = 0.45 * sz.stature_m / 1.755
        width = max(sz.hip_width_m + 2.5 * sz.thigh_radius_m, 0.42)
        x_back = min(self._x_hip() - sz.chest_depth_m / 2 - 0.01, -depth)
        geoms = [
            Geom("seat", "box", (depth / 2, width / 2, 0.03), (-depth / 2, 0.0, h - 0.03), rgba=PROP_RGBA),
            Geom("backrest", "box", (0.02, width / 2, 0.25), (x_back - 0.02, 0.0, h + 0.3), rgba=PROP_RGBA),
            capsule_geom("post", (-depth / 2, 0, 0.08), (-depth / 2, 0, h - 0.06), 0.025, PROP_RGBA),
        ]
        for i, (dx, dy) in enumerate(((0.0, 1.0), (0.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))):
            c = (dx * depth, dy * width / 2, 0.04)
            geoms.append(Geom(f"wheel{i}", "sphere", (0.04,), c, rgba=(0.1, 0.1, 0.1, 1.0)))
            geoms.append(capsule_geom(f"leg{i}", (-depth / 2, 0, 0.08), (c[0], c[1], 0.08), 0.015, PROP_RGBA))
        return tuple(geoms)

    def _links(self) -> list[Link]:
        p = self.params
        sz = self.size
        joints: tuple[Joint, ...] = ()
        if p.movable_platform:
            joints = (
                Joint("platform_forward", (1.0, 0.0, 0.0), (-1.0, 1.0), kind="slide"),
                Joint("platform_lateral", (0.0, 1.0, 0.0), (-1.0, 1.0), kind="slide"),
            )
        root = Link(
            "platform",
            None,
            np.asarray(p.p_world_seat, dtype=float),
            self.R_world_platform,
            joints=joints,
            geoms=self._platform_geoms() if p.with_platform else (),
        )
        colours: dict[str, RGBA] = {k: SHIRT_RGBA for k in ("torso", "left_shoulder", "right_shoulder")}
        colours.update(head=SKIN_RGBA, pelvis=TROUSERS_RGBA)
        for side in SIDES:
            colours.update({f"{side}_upper_arm": SHIRT_RGBA, f"{side}_forearm": SHIRT_RGBA, f"{side}_hand": SKIN_RGBA})
        x_hip = self._x_hip()
        p_trunk = np.array([x_hip, 0.0, self.seat_height_m + p.hip_above_seat_m])
        R_trunk = rot_y(-math.radians(p.trunk_recline_deg))
        links = [root, trunk_link("trunk", p_trunk, R_trunk, sz, colours, parent="platform")]
        for side in SIDES:
            s = lateral_sign(side)
            shoulder = np.array([0.0, s * sz.shoulder_width_m / 2, sz.trunk_length_m])
            links += arm_links(side, "trunk", shoulder, sz, p.left_arm if side == "left" else p.right_arm, colours)
            links += self._leg_links(side, R_trunk)
        return links

    def _leg_links(self, side: str, R_platform_trunk: F64) -> list[Link]:
        """Thigh, shank and foot of one leg; the hips hang off the trunk frame (B)."""
        sz = self.size
        s = lateral_sign(side)
        ranges = self.params.left_leg if side == "left" else self.params.right_leg
        # The leg frame must not recline with the trunk: undo the trunk tilt so that hip flexion 90 deg
        # puts the thigh horizontal.
        R0 = R_platform_trunk.T @ np.diag([1.0, -1.0, -1.0])
        fl, fw = sz.foot_length_m, sz.foot_width_m
        heel_x, toe_x = -0.22 * fl, 0.78 * fl
        ah = sz.ankle_height_m
        foot_h = 0.9 * ah
        return [
            Link(
                f"{side}_thigh",
                "trunk",
                np.array([0.0, s * sz.hip_width_m / 2, 0.0]),
                R0,
                joints=(
                    Joint(f"{side}_hip_flexion", (0.0, 1.0, 0.0), ranges.hip_flexion_rad),
                    Joint(f"{side}_hip_abduction", (s, 0.0, 0.0), ranges.hip_abduction_rad),
                ),
                geoms=(
                    capsule_geom(
                        f"{side}_thigh", (0, 0, 0), (0, 0, sz.thigh_length_m), sz.thigh_radius_m, TROUSERS_RGBA
                    ),
                ),
            ),
            Link(
                f"{side}_shank",
                f"{side}_thigh",
                np.array([0.0, 0.0, sz.thigh_length_m]),
                joints=(Joint(f"{side}_knee_flexion", (0.0, -1.0, 0.0), ranges.knee_flexion_rad),),
                geoms=(
                    capsule_geom(
                        f"{side}_shank", (0, 0, 0), (0, 0, sz.shank_length_m), sz.shank_radius_m, TROUSERS_RGBA
                    ),
                ),
                sites={f"{side}_knee": (0.0, 0.0, 0.0)},
            ),
            Link(
                f"{side}_foot",
                f"{side}_shank",
                np.array([0.0, 0.0, sz.shank_length_m]),
                joints=(Joint(f"{side}_ankle_dorsiflexion", (0.0, 1.0, 0.0), ranges.ankle_dorsiflexion_rad),),
                geoms=(
                    Geom(
                        f"{side}_foot",
                        "box",
                        ((toe_x - heel_x) / 2, fw / 2, foot_h / 2),
                        ((toe_x + heel_x) / 2, 0.0, ah - foot_h / 2),
                        rgba=SKIN_RGBA,
                    ),
                ),
                sites={
                    f"{side}_ankle": (0.0, 0.0, 0.0),
                    f"{side}_heel": (heel_x, 0.0, ah - foot_h / 2),
                    f"{side}_toe": (toe_x, 0.0, ah - foot_h / 2),
                    f"{side}_foot": (0.5 * toe_x, 0.0, ah - foot_h / 2),
                    f"{side}_sole_centre": ((toe_x + heel_x) / 2, 0.0, ah),
                },
            ),
        ]

    # ------------------------------------------------------------------ joint space
    def _idx(self, name: str) -> int:
        if name not in self.joint_names:
            raise InputError(f"joint: {name!r} is not one of {', '.join(self.joint_names)}")
        return self.joint_names.index(name)

    def rest_q(self) -> F64:
        """Seated rest pose: hips and knees 90 deg, feet flat, arms resting forward on the thighs."""
        q = np.zeros(self.n_joints)
        for side in SIDES:
            q[self._idx(f"{side}_hip_flexion")] = math.radians(self.params.withdrawn_hip_deg)
            q[self._idx(f"{side}_knee_flexion")] = math.radians(90.0)
            q[self._idx(f"{side}_shoulder_flexion")] = math.radians(20.0)
            q[self._idx(f"{side}_elbow_flexion")] = math.radians(60.0)
        return np.clip(q, self._ranges[:, 0], self._ranges[:, 1])

    def q_from_dict(self, angles: Mapping[str, float], base: ArrayLike | None = None) -> F64:
        """Joint vector from ``{joint_name: value}`` on top of ``base`` (default :meth:`rest_q`)."""
        q = self.rest_q() if base is None else check_array(base, "base", shape=(self.n_joints,)).copy()
        for name, v in angles.items():
            q[self._idx(name)] = float(v)
        return q

    def qpos_dict(self, q: ArrayLike) -> dict[str, float]:
        """``{mjcf joint name: value}`` for ``world.set_joint_positions``."""
        qv = check_array(q, "q", shape=(self.n_joints,))
        return {self.prefix + j: float(v) for j, v in zip(self.joint_names, qv, strict=True)}

    def sample_q(self, rng: np.random.Generator | int, n: int | None = None) -> F64:
        """Uniform random joint vectors within the ranges, (n_joints,) or (n, n_joints)."""
        g = make_rng(rng)
        lo, hi = self._ranges[:, 0], self._ranges[:, 1]
        shape = (self.n_joints,) if n is None else (int(n), self.n_joints)
        return lo + (hi - lo) * g.random(shape)

    # ------------------------------------------------------------------ posture helpers
    def extend_leg(self, q: ArrayLike | None, side: str, amount: float) -> F64:
        """Leg pose between withdrawn (``amount = 0``) and extended towards the robot (``amount = 1``).

        Knee and hip flexion are interpolated linearly between ``withdrawn_*_deg`` and ``extended_*_deg``
        (clipped into the leg's ranges, so a limited knee extends less); the other joints keep ``q``.

        Args:
            q: starting joint vector (n_joints,), ``None`` = :meth:`rest_q`.
            side: ``"left"`` or ``"right"`` (seed 002 dresses the right foot).
            amount: extension in [0, 1].
        """
        check_side(side)
        a = check_in_range(amount, "amount", 0.0, 1.0)
        p = self.params
        knee = math.radians(p.withdrawn_knee_deg + a * (p.extended_knee_deg - p.withdrawn_knee_deg))
        hip = math.radians(p.withdrawn_hip_deg + a * (p.extended_hip_deg - p.withdrawn_hip_deg))
        out = self.q_from_dict({f"{side}_knee_flexion": knee, f"{side}_hip_flexion": hip}, base=q)
        return np.clip(out, self._ranges[:, 0], self._ranges[:, 1])

    def arm_pose_pointing_at(
        self,
        target: ArrayLike,
        side: str = "right",
        q: ArrayLike | None = None,
        azimuth_bias_rad: float = 0.0,
        elevation_bias_rad: float = 0.0,
        upper_arm_droop_rad: float = math.radians(15.0),
    ) -> PointingPose:
        """Arm pose whose elbow -> wrist ray (seed 002 eq. (1)) points at ``target`` with a bias.

        The upper arm points from the shoulder towards the target, lowered by ``upper_arm_droop_rad``
        (a relaxed, slightly bent pointing arm); the forearm then points from the elbow along the target
        direction rotated by ``azimuth_bias_rad`` about the vertical (counter-clockwise seen from above,
        the user's habitual pointing error that seed 002's calibration, Algorithm 1, corrects) and by
        ``elevation_bias_rad`` upwards. Joint angles follow in closed form; limits clip them.

        Args:
            target: (3,) point in the world [m] (e.g. a shoe on the platform).
            side: pointing arm.
            q: starting joint vector, ``None`` = :meth:`rest_q`.
            azimuth_bias_rad, elevation_bias_rad: angular bias of the pointing ray [rad].
            upper_arm_droop_rad: angle of the upper arm below the shoulder -> target line [rad].
        """
        check_side(side)
        p_t = check_array(target, "target", shape=(3,))
        q0 = self.rest_q() if q is None else check_array(q, "q", shape=(self.n_joints,)).copy()
        Rl, pl = self.tree.link_poses(q0)
        trunk = self.tree.link_index("trunk")
        R_world_trunk, p_world_trunk = Rl[0, trunk], pl[0, trunk]
        s = lateral_sign(side)
        p_sh = p_world_trunk + R_world_trunk @ np.array(
            [0.0, s * self.size.shoulder_width_m / 2, self.size.trunk_length_m]
        )
        # Upper-arm direction: towards the target, lowered by the droop angle.
        d0 = unit(p_t - p_sh)
        horiz = np.array([d0[0], d0[1], 0.0])
        el = math.atan2(d0[2], np.linalg.norm(horiz)) - upper_arm_droop_rad
        hd = unit(horiz) if np.linalg.norm(horiz) > 1e-9 else R_world_trunk[:, 0]
        u_ua = math.cos(el) * hd + np.array([0.0, 0.0, math.sin(el)])
        p_el = p_sh + self.size.upper_arm_length_m * u_ua
        # Forearm direction: elbow -> target, with the bias.
        d = unit(p_t - p_el)
        az = math.atan2(d[1], d[0]) + azimuth_bias_rad
        ev = math.atan2(d[2], math.hypot(d[0], d[1])) + elevation_bias_rad
        d_fa = np.array([math.cos(ev) * math.cos(az), math.cos(ev) * math.sin(az), math.sin(ev)])
        # Closed-form shoulder/elbow angles (arm module's joint order; frame A after flexion/abduction).
        R0 = np.diag([1.0, -1.0, -1.0])
        u_b = R_world_trunk.T @ u_ua
        flex = math.atan2(u_b[0], -u_b[2])
        abd = s * math.asin(float(np.clip(u_b[1], -1.0, 1.0)))
        R_trunk_A = R0 @ rot_y(flex) @ rot_x(s * abd)
        d_a = R_trunk_A.T @ (R_world_trunk.T @ d_fa)
        elbow = math.acos(float(np.clip(d_a[2], -1.0, 1.0)))
        rot = s * math.atan2(d_a[1], d_a[0]) if elbow > 1e-9 else 0.0
        out = self.q_from_dict(
            {
                f"{side}_shoulder_flexion": flex,
                f"{side}_shoulder_abduction": abd,
                f"{side}_shoulder_rotation": rot,
                f"{side}_elbow_flexion": elbow,
                f"{side}_wrist_flexion": 0.0,
            },
            base=q0,
        )
        out = np.clip(out, self._ranges[:, 0], self._ranges[:, 1])
        pts = self.points(out)
        ray = pts[f"{side}_wrist"] - pts[f"{side}_elbow"]
        err = float(math.acos(float(np.clip(np.dot(unit(ray), d_fa), -1.0, 1.0))))
        return PointingPose(out, pts[f"{side}_elbow"], pts[f"{side}_wrist"], err)

    # ------------------------------------------------------------------ read-outs
    def points(self, q: ArrayLike | None = None) -> dict[str, F64]:
        """All named points in the world [m] ((3,) each, or (n, 3) for a batch q)."""
        return self.tree.site_positions(self.rest_q() if q is None else q)

    def joint_positions(self, q: ArrayLike | None = None) -> dict[str, F64]:
        """Hips, knees, ankles, feet, shoulders, elbows, wrists, hands per side (vectorised like points)."""
        pts = self.points(q)
        keys = ("hip", "knee", "ankle", "foot", "shoulder", "elbow", "wrist", "hand")
        return {f"{side}_{k}": pts[f"{side}_{k}"] for side in SIDES for k in keys}

    def foot_capsule(self, side: str, q: ArrayLike | None = None) -> BodyCapsule:
        """The foot for the shoe mechanics: base = heel, tip = toe (the foot enters a shoe toe first).

        Radius = perimeter-equivalent radius of the foot's width x height cross-section [m].
        """
        check_side(side)
        pts = self.points(q)
        a, b = self.size.foot_width_m / 2, 0.9 * self.size.ankle_height_m / 2
        r = (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b))) / 2
        return BodyCapsule(f"{side}_foot", tuple3(pts[f"{side}_heel"]), tuple3(pts[f"{side}_toe"]), r)

    def sole(self, side: str, q: ArrayLike | None = None) -> tuple[F64, F64, float, float]:
        """The sole rectangle: ``(centre (3,), R_world_foot (3, 3), length_m, width_m)``.

        ``R_world_foot`` columns: x heel -> toe, z out of the sole (downwards for a flat foot), y = z x x.
        """
        check_side(side)
        q_ = self.rest_q() if q is None else q
        R, _ = self.tree.link_poses(q_)
        i = self.tree.link_index(f"{side}_foot")
        pts = self.points(q_)
        fl = self.size.foot_length_m
        return pts[f"{side}_sole_centre"], R[0, i].copy(), fl, self.size.foot_width_m

    def shank_axis(self, side: str, q: ArrayLike | None = None) -> F64:
        """(3,) unit knee -> ankle direction (the axis the seed 002 robot aligns the shoe with)."""
        pts = self.points(q)
        return unit(pts[f"{side}_ankle"] - pts[f"{side}_knee"])

    def skeleton(self, q: ArrayLike | None = None) -> KinectSkeleton:
        """Kinect v2 read-out with all 25 joints tracked."""
        if q is not None and np.ndim(q) != 1:
            raise InputError("q: skeleton takes one joint vector (n_joints,)")
        return skeleton_from_points(self.points(q))

    def mjcf(self, collisions: bool = True) -> str:
        """MJCF ``<body>`` of platform + user with hinge joints ``prefix + joint_name``.

        The compiled model starts in :meth:`rest_q` (joint ``ref`` values), so ``qpos0`` is the seated
        rest pose; ``qpos`` values are the same absolute angles as ``q`` here.
        """
        return self.tree.mjcf(rest_q=self.rest_q(), collisions=collisions)

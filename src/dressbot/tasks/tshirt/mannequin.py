"""The seed 001 mannequin as the T-shirt system sees it: both arms stretched towards the robot.

By default the geometry comes from the shared :class:`dressbot.humans.Mannequin`, scaled to a
5th-percentile female (``MannequinParams.size = "female_5th"``, seed 001's "soft mannequin") and placed in
front of a Baxter whose base is 0.93 m above the floor, SpineBase at (1.2, 0, 0.55) m in the world, arms
splayed 20 deg (docs/tshirt.md, "Placement"); ``MannequinParams(source="standin")`` selects the local
stand-in written before it existed (kept for comparison). Either way this module gives,
per *robot* arm, the hand, forearm and upper-arm :class:`~dressbot.garments.tube.BodyCapsule` (tip
towards the robot), the wrist and shoulder landmark points, and a torso/head for the depth image. Frame:
the robot base frame (x forward towards the mannequin, y left, z up) [m]. The mannequin faces the robot,
so the robot's left arm dresses the mannequin's right arm.

Seed 001, Fig. 4: the angle of inclination is the angle between the arm and the horizontal, positive
when the arms point upwards. Both arms rotate about their shoulder in the vertical plane (the paper
changed it "by keeping arms at various heights" on a stand).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from dressbot.core.checks import check_in_range
from dressbot.garments.tube import BodyCapsule

if TYPE_CHECKING:
    from dressbot.humans import MannequinParams as HumansParamsT

F64 = NDArray[np.float64]

ARMS = ("left", "right")


@dataclass(frozen=True)
class MannequinParams:
    """Geometry and placement of the soft mannequin.

    The default (``source="humans"``, ``size="female_5th"``) is the shared :class:`dressbot.humans.Mannequin`
    scaled to a 5th-percentile female; its lengths and radii come from ``dressbot.humans.body_size``. The
    length and radius fields below belong to the local stand-in only (``source="standin"``: roughly
    50th-percentile adult values, perimeter-equivalent radii) and are unused by default.

    Attributes:
        shoulder_x_m: distance of the shoulders in front of the robot base [m].
        shoulder_half_width_m: |y| of each shoulder joint [m].
        shoulder_z_m: shoulder height in the robot base frame [m].
        upper_arm_length_m: shoulder to elbow [m] (stand-in; adult ~0.29).
        forearm_length_m: elbow to wrist [m] (adult ~0.26).
        hand_length_m: wrist to fingertips [m] (adult ~0.19).
        upper_arm_radius_m: radius of a capsule with the upper arm's ~0.30 m girth [m].
        forearm_radius_m: radius for the forearm's ~0.24 m girth [m].
        hand_radius_m: radius for the open hand's ~0.21 m girth [m].
        torso_radius_m: radius of the torso capsule (depth image only) [m].
        source: ``"humans"`` (dressbot.humans.Mannequin; the length/radius fields above are then unused)
            or ``"standin"``.
        robot_base_z_m: height of the robot base above the floor in the shared world [m].
        size: body-size preset of ``dressbot.humans.body_size`` (``source="humans"`` only).
        p_world_base: SpineBase of the humans mannequin in the world [m] (``source="humans"`` only).
            Default: a 5th-percentile female ("soft mannequin") with SpineBase at (1.2, 0, 0.55) m, so that
            the clothing path (2 cm before the fingertips to 6 cm before the shoulder, grasp 7 cm above the
            arm axis — 10 cm since issue 12, not re-checked —, gripper pointing along the arm) is inside the
            simulated Baxter's dexterous workspace for inclinations -30..+30 deg (IK position error <= 3 mm;
            docs/tshirt.md, "Placement").
        horizontal_angle_deg: each arm's splay away from straight ahead [deg] (``source="humans"`` only).
    """

    shoulder_x_m: float = 1.15
    shoulder_half_width_m: float = 0.19
    shoulder_z_m: float = 0.25
    upper_arm_length_m: float = 0.29
    forearm_length_m: float = 0.26
    hand_length_m: float = 0.19
    upper_arm_radius_m: float = 0.048
    forearm_radius_m: float = 0.038
    hand_radius_m: float = 0.033
    torso_radius_m: float = 0.15
    source: Literal["humans", "standin"] = "humans"
    robot_base_z_m: float = 0.93
    size: str = "female_5th"
    p_world_base: tuple[float, float, float] = (1.2, 0.0, 0.55)
    horizontal_angle_deg: float = 20.0

    def humans_params(self, inclination_deg: float) -> HumansParamsT:
        """The :class:`dressbot.humans.MannequinParams` of this placement at ``inclination_deg``."""
        from dressbot.humans import MannequinParams as HumansParams
        from dressbot.humans import body_size

        return HumansParams(size=body_size(self.size), p_world_base=self.p_world_base,
                            inclination_deg=inclination_deg, horizontal_angle_deg=self.horizontal_angle_deg)


@dataclass(frozen=True)
class ArmGeometry:
    """One arm in the robot base frame.

    Attributes:
        segments: (hand, forearm, upper arm) capsules, ordered from the fingertips to the shoulder.
        wrist: (3,) wrist joint [m].
        shoulder: (3,) shoulder joint [m].
        direction: (3,) unit vector from the shoulder to the fingertips.
    """

    segments: tuple[BodyCapsule, BodyCapsule, BodyCapsule]
    wrist: F64
    shoulder: F64
    direction: F64

    @property
    def length_m(self) -> float:
        """Fingertips to shoulder along the chain [m]."""
        return float(sum(c.length_m for c in self.segments))


def _shifted(c: BodyCapsule, name: str, off: F64) -> BodyCapsule:
    """``c`` renamed and translated by ``-off`` (world -> robot base frame)."""
    b = tuple(map(float, np.asarray(c.base, dtype=float) - off))
    t = tuple(map(float, np.asarray(c.tip, dtype=float) - off))
    return BodyCapsule(name, b, t, float(c.radius_m))  # type: ignore[arg-type]


class Mannequin:
    """The mannequin at one inclination.

    Args:
        inclination_deg: angle of the arms to the horizontal [deg], positive upwards (Fig. 4).
        params: geometry.
    """

    def __init__(self, inclination_deg: float = 0.0, params: MannequinParams | None = None) -> None:
        self.inclination_deg = check_in_range(inclination_deg, "inclination_deg", -80.0, 80.0)
        self.params = params if params is not None else MannequinParams()
        self._torso: tuple[F64, F64] | None = None
        self._head: F64 | None = None
        if self.params.source == "humans":
            self.arms = self._arms_from_humans()
        else:
            self.arms = {arm: self._arm(arm) for arm in ARMS}

    def _arms_from_humans(self) -> dict[str, ArmGeometry]:
        from dressbot.humans import Mannequin as HumansMannequin

        mq = HumansMannequin(self.params.humans_params(self.inclination_deg))
        off = np.array([0.0, 0.0, self.params.robot_base_z_m])
        pts = {k: np.asarray(v, dtype=float) - off for k, v in mq.points.items()}
        self._torso = (pts["spine_base"], pts["spine_shoulder"])
        self._head = pts["head"]
        out: dict[str, ArmGeometry] = {}
        for arm, side in (("left", "right"), ("right", "left")):  # the subject faces the robot
            caps = mq.arm_capsules(side)

            segs = tuple(_shifted(caps[part], f"{arm}_{part}", off) for part in ("hand", "forearm", "upper_arm"))
            sh, wr = pts[f"{side}_shoulder"], pts[f"{side}_wrist"]
            d = segs[0].tip_array - sh
            out[arm] = ArmGeometry(segs, wr, sh, d / np.linalg.norm(d))  # type: ignore[arg-type]
        return out

    def _arm(self, arm: str) -> ArmGeometry:
        p = self.params
        phi = math.radians(self.inclination_deg)
        sign = 1.0 if arm == "left" else -1.0  # robot's left arm dresses the arm on the robot's left
        sh = np.array([p.shoulder_x_m, sign * p.shoulder_half_width_m, p.shoulder_z_m])
        d = np.array([-math.cos(phi), 0.0, math.sin(phi)])
        elbow = sh + p.upper_arm_length_m * d
        wrist = elbow + p.forearm_length_m * d
        tip = wrist + p.hand_length_m * d

        def cap(name: str, base: F64, tip_: F64, r: float) -> BodyCapsule:
            return BodyCapsule(f"{arm}_{name}", tuple(map(float, base)), tuple(map(float, tip_)), r)  # type: ignore[arg-type]

        segs = (
            cap("hand", wrist, tip, p.hand_radius_m),
            cap("forearm", elbow, wrist, p.forearm_radius_m),
            cap("upper_arm", sh, elbow, p.upper_arm_radius_m),
        )
        return ArmGeometry(segs, wrist, sh, d)

    def depth_capsules(self) -> list[tuple[F64, F64, float]]:
        """All capsules (a, b, radius) visible to the depth camera: arms, torso and head [m]."""
        p = self.params
        out = [(c.base_array, c.tip_array, c.radius_m) for a in ARMS for c in self.arms[a].segments]
        if self._torso is not None and self._head is not None:
            out.append((self._torso[0], self._torso[1] - np.array([0.0, 0.0, 0.02]), p.torso_radius_m))
            out.append((self._head, self._head, 0.1))
            return out
        x_t = p.shoulder_x_m + 0.05
        out.append((np.array([x_t, 0.0, p.shoulder_z_m - 0.45]), np.array([x_t, 0.0, p.shoulder_z_m - 0.02]),
                    p.torso_radius_m))
        out.append((np.array([x_t, 0.0, p.shoulder_z_m + 0.2]), np.array([x_t, 0.0, p.shoulder_z_m + 0.2]), 0.1))
        return out

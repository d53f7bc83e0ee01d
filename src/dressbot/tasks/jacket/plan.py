"""Table I of seed 003: gripper goals of the six steps of personalised jacket dressing.

The grippers hold the jacket's shoulder areas.  Goal positions are fixed by the joints estimated once
at the start (robot frame) and, in step 2, by the user's right-hand movement model (eqs. (3)-(4)):

=====  ===========================  ====================================
step   robot left gripper           robot right gripper
=====  ===========================  ====================================
1      left shoulder area           right shoulder area
2      right shoulder area          right hand + user-specific offset
3      towards left shoulder        right forearm
4      towards left shoulder        right upper arm
5      towards left shoulder        right shoulder
6      left shoulder area           no movement
=====  ===========================  ====================================

"Area" goals keep a short distance from the user (behind and above the shoulder).  The right gripper
holds the armhole ``armhole_drop_m`` above the ring, so its goals are the body points raised by that
drop.  Placement modes for step 2: ``"personalised"`` (eq. (4) over reaching-without-difficulty
components, the paper's experiment), ``"rehabilitation"`` (the same over reaching-with-difficulty
components) and ``"naive"`` (the current hand position, no user model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_choice
from dressbot.core.errors import PerceptionError
from dressbot.perception.part_labels import PARTS
from dressbot.usermodel.regions import Region, RegionChoice, choose_component

F64 = NDArray[np.float64]

Mode = Literal["personalised", "rehabilitation", "naive"]
MODES: tuple[str, ...] = ("personalised", "rehabilitation", "naive")

#: steps of Table I in which the right gripper pulls the armhole along the user's arm (the hand is in it
#: after step 2; step 3 forearm, 4 upper arm, 5 shoulder: seed 003 §IV-B "pull the jacket along with the
#: right forearm")
ALONG_ARM_STEPS: tuple[int, ...] = (3, 4, 5)


@dataclass(frozen=True)
class PlanConfig:
    """Parameters of the Table I plan (robot frame, metres).

    Attributes:
        shoulder_area_offset_m: gripper goal relative to an estimated shoulder for "shoulder area": the
            shoulder part's centroid lies on the upper back, about half a shoulder width (~8 cm) inside
            the shoulder joint, so the goal is 8 cm outwards and 6 cm up from it (just above the top of
            the shoulder): (x, y outwards, z) [m]; y is mirrored for the right side.
        armhole_drop_m: the right gripper is this far above the armhole it holds (the jacket's armhole
            hangs below its shoulder); every right-gripper goal is the armhole goal raised by it, so in
            steps 3-5 the armhole is centred on the arm and the gripper stays this far above it.
        towards_fractions: how far the left gripper has gone from the right to the left shoulder area at
            steps 3, 4, 5 (step 6 reaches it).
        move_time_s: duration of each move (§IV-B: 3 s).
        min_arm_distance_m: the arms may never come closer than this (link axis to link axis) [m].
        weighted_eq4: minimise pi_k d_k as printed in eq. (4) (True) or the plain distance d_k.
        refold_beyond_m: when the step-2 goal moves the hand at least this far from its start estimate
            [m], steps 3-5 follow a model of the arm after the reach (:func:`refolded_arm_goals`) instead
            of the start estimates; None: always the start estimates (seed 003's rule). Seed 003
            (§III-C) plans steps 3-5 on the start pose, assuming "the changes between the new positions
            of right upper arm and forearm after step 2 and their starting positions are very small". A
            personalised goal moves the hand 0.10-0.44 m (median ~0.21, dev) and the user's reach folds
            the arm, elbow down, so the start estimates of forearm and upper arm are 0.1-0.3 m off the
            arm (fifth session). 0 (always; sixth session): the naive goal is the hand *estimate*, and in
            every naive dev trial that failed with the right arm not done that estimate was 0.25-0.35 m
            from the hand (dressed trials: up to 0.26 m), so the naive reach folds the arm as well and the
            robot cannot tell it from its own goal (the fifth session's 0.10 never refolded a naive plan).
            The robot knows where the hand is after step 2 (in the armhole it put at the step-2 goal; the
            user says so) and that the shoulder stays (the torso does not move, §III-A); the elbow is the
            lowest point the two segment lengths allow (the arm hangs; :func:`hanging_elbow`), 3 cm from
            the simulated user's elbow in the traced trial. Only estimates and the body size are used.
        upper_arm_m, forearm_to_hand_centre_m: the user's upper arm (shoulder -> elbow) and elbow ->
            hand centre (forearm + half the hand) [m]: ``humans.anthropometry`` of the trials'
            ``male_50th`` (0.186 H and (0.146 + 0.054) H, H = 1.755 m; Winter 2009).
        beside_upper_arm_m: how far the armhole goals of the refolded plan are behind the hanging upper
            arm's axis, on the forearm's horizontal line continued past the elbow [m]: 0.075, the armhole
            radius (its rim clear of the elbow).
        outward_of_upper_arm_m: how far those goals are also outwards of the upper arm, horizontally and
            square to the forearm's line, away from the torso (the estimated left -> right shoulder
            direction) [m]. The gripper is ``armhole_drop_m`` above the armhole, so with the armhole beside
            the upper arm it is beside it too: 0.15 = upper-arm radius 0.05 + gripper box 0.065 + 0.035
            for the elbow estimate's error (3 cm traced). With 0 (the fifth session) the gripper box met
            the hanging upper arm in step 3 of 14 of 30 dev personalised trials (13-40 N sensed, 3-7 N
            garment); 0.075 behind + 0.15 outwards holds the ring 0.17 m off the arm's axis, which the
            draped jacket resists with 30 N/m x 0.17 m = 5 N (sixth session, docs/jacket.md).
        elbow_rise_fraction: step 3's armhole goal is this fraction of the way up the hanging upper arm
            from the hanging elbow: 0.2 (~6 cm). The hanging elbow is the *lowest* elbow the segments
            allow, so the user's elbow is at or above it; an armhole held past the elbow but below the
            upper arm's start cannot pass onto the upper arm, and the forearm's band stretches at 300 N/m
            (traced, dev study 0, level 0.5, with the goal at the elbow's height: 16.9 N in step 3).
        shoulder_overshoot_m: step 5 of the refolded plan puts the armhole this far past the shoulder
            joint along the upper arm [m], so that it reaches the shoulder end: 0.10. The fifth session's
            0.02 bounded the band's stretch at the shoulder (300 N/m x 0.02 m = 6 N) and left the armhole
            7 mm short of it in the traced trial; since the coordinator's fix the update in which the ring
            reaches the shoulder charges only the friction it slid against (``garments/jacket.py``), so
            the overshoot no longer costs a stretch. Dev studies 0-9 (sixth session): 0.06 left 2 of 30
            personalised trials on the upper arm short of the shoulder at 6.7-7.4 N; 0.10 dressed both and
            changed no other trial.
    """

    shoulder_area_offset_m: tuple[float, float, float] = (0.0, 0.08, 0.06)
    armhole_drop_m: float = 0.12
    towards_fractions: tuple[float, float, float] = (0.5, 0.75, 0.9)
    move_time_s: float = 3.0
    min_arm_distance_m: float = 0.12
    weighted_eq4: bool = True
    refold_beyond_m: float | None = 0.0
    upper_arm_m: float = 0.186 * 1.755
    forearm_to_hand_centre_m: float = (0.146 + 0.054) * 1.755
    beside_upper_arm_m: float = 0.075
    outward_of_upper_arm_m: float = 0.15
    elbow_rise_fraction: float = 0.2
    shoulder_overshoot_m: float = 0.10


class PlanStep(NamedTuple):
    """Goals of one step: positions (3,) [m] in the robot frame (None: no movement)."""

    step: int
    left: F64 | None
    right: F64 | None


class JacketPlan(NamedTuple):
    """The six steps plus what step 2 chose.

    Attributes:
        steps: the six :class:`PlanStep`.
        armhole_target: (3,) where the right armhole is presented in step 2 [m].
        choice: the eq. (4) component choice (None for the naive mode).
        p_hand: (3,) the estimated current right-hand position [m].
    """

    steps: list[PlanStep]
    armhole_target: F64
    choice: RegionChoice | None
    p_hand: F64


def _part(joints: F64, name: str) -> F64:
    p = joints[PARTS.index(name)]
    if not np.all(np.isfinite(p)):
        raise PerceptionError(f"plan: the {name.replace('_', ' ')} was not seen at the start; cannot plan",
                              hint="make sure the user is in the head camera's view with both arms visible")
    return p


def plan_table1(joints_robot: ArrayLike, hand_weights: ArrayLike | None, hand_means: ArrayLike | None,
                mode: str = "personalised", config: PlanConfig | None = None) -> JacketPlan:
    """Gripper goals of Table I.

    Args:
        joints_robot: (8, 3) estimated part positions at the start (``PARTS`` order) [m], robot frame.
        hand_weights, hand_means: the right hand's movement model, (K,) and (K, 3) [m] robot frame
            (unused in the naive mode).
        mode: ``"personalised"``, ``"rehabilitation"`` or ``"naive"``.
        config: plan parameters.
    """
    cfg = config or PlanConfig()
    check_choice(mode, "mode", MODES)
    J = check_array(joints_robot, "joints_robot", shape=(8, 3), allow_nan=True)
    off = np.asarray(cfg.shoulder_area_offset_m)
    mirror = np.array([1.0, -1.0, 1.0])
    l_sh, r_sh = _part(J, "l_shoulder") + off, _part(J, "r_shoulder") + off * mirror
    p_hand = _part(J, "r_hand")
    choice: RegionChoice | None = None
    if mode == "naive":
        target = p_hand.copy()
    else:
        if hand_weights is None or hand_means is None:
            raise PerceptionError("plan: the personalised modes need the right hand's movement model",
                                  hint="record Motions A-D for the user (usermodel.profiles)")
        region = Region.WITHOUT_DIFFICULTY if mode == "personalised" else Region.WITH_DIFFICULTY
        # seed 003, eqs. (3)-(4): the armhole goes to the chosen component's mean
        choice = choose_component(p_hand, hand_weights, hand_means, region=region, weighted=cfg.weighted_eq4)
        target = choice.target
    up = np.array([0.0, 0.0, 1.0])
    drop = cfg.armhole_drop_m * up
    fr = cfg.towards_fractions
    towards = [r_sh + f * (l_sh - r_sh) for f in fr]
    forearm, upper_arm, shoulder = _part(J, "r_forearm"), _part(J, "r_upper_arm"), _part(J, "r_shoulder")
    if cfg.refold_beyond_m is not None and float(np.linalg.norm(target - p_hand)) >= cfg.refold_beyond_m:
        # the shoulder joint: the shoulder part's centroid moved outwards, as for the shoulder area
        joint = shoulder + off * mirror * np.array([0.0, 1.0, 0.0])
        outward = shoulder - _part(J, "l_shoulder")  # from the torso towards the right arm
        forearm, upper_arm, shoulder = refolded_arm_goals(joint, target, outward, cfg)
    steps = [
        PlanStep(1, l_sh, r_sh),
        PlanStep(2, r_sh, target + drop),
        PlanStep(3, towards[0], forearm + drop),
        PlanStep(4, towards[1], upper_arm + drop),
        PlanStep(5, towards[2], shoulder + drop),
        PlanStep(6, l_sh, None),
    ]
    return JacketPlan(steps, target, choice, p_hand)


def hanging_elbow(shoulder_m: ArrayLike, hand_m: ArrayLike, upper_m: float, lower_m: float) -> F64:
    """The lowest elbow (3,) [m] of an arm with its shoulder joint at ``shoulder_m`` and its hand centre at
    ``hand_m`` (robot frame, z up): the point of the circle at ``upper_m`` from the shoulder and
    ``lower_m`` from the hand that is lowest (a relaxed arm hangs); on the shoulder -> hand line when
    the hand is out of (or at the limit of) that reach."""
    S, H = np.asarray(shoulder_m, dtype=float), np.asarray(hand_m, dtype=float)
    d = float(np.linalg.norm(H - S))
    n = (H - S) / max(d, 1e-9)
    if d >= upper_m + lower_m or d <= abs(upper_m - lower_m):
        out: F64 = S + upper_m * n
        return out
    a = (upper_m**2 - lower_m**2 + d**2) / (2.0 * d)  # the circle's centre, along shoulder -> hand
    r = math.sqrt(max(upper_m**2 - a**2, 0.0))
    down = np.array([0.0, 0.0, -1.0])
    v = down - float(down @ n) * n
    nv = float(np.linalg.norm(v))
    out = S + a * n + (r / nv) * v if nv > 1e-9 else S + a * n
    return out


def refolded_arm_goals(shoulder_joint_m: F64, hand_m: F64, outward_m: ArrayLike,
                       cfg: PlanConfig) -> tuple[F64, F64, F64]:
    """Armhole goals (3,) [m] of steps 3, 4, 5 on the arm after the step-2 reach
    (:attr:`PlanConfig.refold_beyond_m`): ``elbow_rise_fraction`` of the way up the upper arm from the
    hanging elbow, halfway up it, and ``shoulder_overshoot_m`` past the shoulder joint; each offset
    horizontally from the upper arm by ``beside_upper_arm_m`` on the forearm's line continued past the
    elbow (the armhole passes the elbow along the forearm, then slides up the upper arm) and by
    ``outward_of_upper_arm_m`` square to it, towards ``outward_m`` (a direction away from the torso),
    so that the gripper above the armhole passes beside the hanging upper arm, not into it."""
    E = hanging_elbow(shoulder_joint_m, hand_m, cfg.upper_arm_m, cfg.forearm_to_hand_centre_m)
    u = E - np.asarray(hand_m, dtype=float)
    u[2] = 0.0
    nu = float(np.linalg.norm(u))
    back = u / nu if nu > 1e-9 else np.zeros(3)
    w = np.asarray(outward_m, dtype=float).copy()
    w[2] = 0.0
    w -= float(w @ back) * back
    nw = float(np.linalg.norm(w))
    out = w / nw if nw > 1e-9 else np.zeros(3)
    side = cfg.beside_upper_arm_m * back + cfg.outward_of_upper_arm_m * out
    up_arm = shoulder_joint_m - E
    along = up_arm / max(float(np.linalg.norm(up_arm)), 1e-9)
    return (E + cfg.elbow_rise_fraction * up_arm + side, E + 0.5 * up_arm + side,
            shoulder_joint_m + side + cfg.shoulder_overshoot_m * along)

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
        follow_reach: steps 3-4 plan on the start estimates of forearm and upper arm moved with the
            hand's step-2 move (True), or on the start estimates themselves (False, seed 003 §III-C's
            assumption that the arm barely moves). Seed 003 assumes "the changes between the new
            positions of right upper arm and forearm after step 2 and their starting positions are very
            small"; a personalised step-2 goal moves the hand 0.15-0.26 m (median 0.21, fourth session),
            so the assumption fails and steps 3-4 pull the armhole off the arm. The robot knows where
            the hand went (into the armhole it placed at the step-2 goal) and that the shoulder stays
            (§III-A: the torso does not move), so each arm point is moved by the hand's move times its
            distance from the shoulder over the hand's (the arm swinging about the shoulder as one
            straight link; our model, 2026-12-22, fifth session). The naive mode's hand does not move.
            Off by default: on dev studies 0-5 it dressed 2 of 18 personalised users against 4 of 18
            without it (the reach folds the arm, elbow down, rather than swinging it; docs/jacket.md).
    """

    shoulder_area_offset_m: tuple[float, float, float] = (0.0, 0.08, 0.06)
    armhole_drop_m: float = 0.12
    towards_fractions: tuple[float, float, float] = (0.5, 0.75, 0.9)
    move_time_s: float = 3.0
    min_arm_distance_m: float = 0.12
    weighted_eq4: bool = True
    follow_reach: bool = False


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
    forearm, upper_arm = _part(J, "r_forearm"), _part(J, "r_upper_arm")
    if cfg.follow_reach:
        # the arm swings about the shoulder joint (the shoulder centroid moved outwards, as for the area)
        pivot = _part(J, "r_shoulder") + off * mirror * np.array([0.0, 1.0, 0.0])
        forearm, upper_arm = (follow_hand_move(p, pivot, p_hand, target) for p in (forearm, upper_arm))
    steps = [
        PlanStep(1, l_sh, r_sh),
        PlanStep(2, r_sh, target + drop),
        PlanStep(3, towards[0], forearm + drop),
        PlanStep(4, towards[1], upper_arm + drop),
        PlanStep(5, towards[2], _part(J, "r_shoulder") + drop),
        PlanStep(6, l_sh, None),
    ]
    return JacketPlan(steps, target, choice, p_hand)


def follow_hand_move(point_m: ArrayLike, pivot_m: ArrayLike, hand_m: ArrayLike, hand_new_m: ArrayLike) -> F64:
    """``point_m`` (3,) [m] of the arm moved with the hand from ``hand_m`` to ``hand_new_m``: by the hand's
    move times the point's distance from ``pivot_m`` (the shoulder) over the hand's (a straight arm
    swinging about the shoulder moves each point in proportion to its radius); all robot frame."""
    p, c, h, h1 = (np.asarray(v, dtype=float) for v in (point_m, pivot_m, hand_m, hand_new_m))
    r_hand = float(np.linalg.norm(h - c))
    w = 0.0 if r_hand < 1e-9 else min(1.0, float(np.linalg.norm(p - c)) / r_hand)
    out: F64 = p + w * (h1 - h)
    return out


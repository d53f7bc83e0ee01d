"""Joint goals and a safe order of arm moves for one step of Table I (seed 003, §IV-B).

Each step's gripper goals (robot frame) become joint goals by IK through the robot's own kinematic
model (:func:`~dressbot.control.ik.solve_ik_for_robot`), gripper pointing down, position-only if that
fails. The two arms must keep ``min_arm_distance_m`` between their links (elbow outwards) on the whole
planned joint path (each move is a minimum-jerk joint interpolation): both arms together, else one
after the other, else the left goal moves away from the right arm and the check is repeated.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.ik import IKConfig, IKResult, solve_ik_for_robot
from dressbot.control.trajectory import minimum_jerk
from dressbot.core.errors import SafetyStop, UnreachableError
from dressbot.humans import UpperBody
from dressbot.robots.baxter import JOINTS as BAXTER_JOINTS
from dressbot.sim.arm_geometry import ArmLinkDistance
from dressbot.sim.interfaces import Robot
from dressbot.tasks.jacket.plan import JacketPlan, PlanStep

F64 = NDArray[np.float64]

#: samples of the min-jerk path per leg on which the arm distance is checked
PATH_SAMPLES = 11
#: left goals moved away (and checked) before the step is given up
LEFT_ADJUST_TRIES = 3

#: an order of moves: groups of arms that move together, one group after the other
Schedule = list[tuple[str, ...]]
#: distance [m] between the arms' links at joint vectors (q_left, q_right)
ArmDistance = Callable[[F64, F64], float]


#: Baxter's link capsule radii s0 .. w2 (robots/baxter.py, 75 .. 40 mm): a link's centre line closer than
#: its radius to the user touches them [m]
ROBOT_LINK_RADII_M = tuple(j.radius_m for j in BAXTER_JOINTS)
#: the gripper on the hand -> tip segment (robots/baxter.py): its box (half-diagonal 65 mm) on the first
#: 25 mm, then the closed fingers (half-extent ~15 mm) [m, m, m]
GRIPPER_BOX_RADIUS_M, GRIPPER_BOX_LENGTH_M, GRIPPER_FINGER_RADIUS_M = 0.065, 0.025, 0.015
#: clearance the planned arm paths keep from the user's skin beyond the link radius [m] (our choice,
#: issue 12: the joint path is checked on PATH_SAMPLES poses, between which a link moves up to ~5 cm)
USER_CLEARANCE_M = 0.03
#: a goal whose gripper comes closer than this to the user's skin is raised until it does not [m]: the
#: "shoulder area" goals hold the jacket just above the shoulder (plan.PlanConfig), i.e. at the skin
#: within the pose estimate's error, and a gripper pressed on the shoulder stops the robot (our choice,
#: issue 12: the fabric's thickness and 5 mm)
GOAL_SKIN_GAP_M = 0.01
#: heights above a goal tried as the via point of a move that passes too close to the user [m]
VIA_HEIGHTS_M = (0.15, 0.25, 0.35)
#: a leg that leaves or reaches a pose closer to the user than USER_CLEARANCE_M may come this much closer
#: than that pose on the way [m]
VIA_TOLERANCE_M = 0.005
#: robot link centre lines are sampled this densely for the clearance check [m]
LINK_SAMPLE_M = 0.01


@functools.cache
def _link_sampling(counts: tuple[int, ...]) -> tuple[NDArray[np.int64], F64, F64]:
    """For links sampled at ``counts`` points each: the link index (m,) of every sample, its position
    ``t`` (m,) along the link (``linspace(0, 1, count)``) and the link's radius (m,) [m]
    (:data:`ROBOT_LINK_RADII_M`; the last link's is set per pose)."""
    link = np.concatenate([np.full(n, k, dtype=np.int64) for k, n in enumerate(counts)])
    t = np.concatenate([np.linspace(0.0, 1.0, n) for n in counts])
    radius = np.concatenate([np.full(n, ROBOT_LINK_RADII_M[min(k, len(ROBOT_LINK_RADII_M) - 1)])
                             for k, n in enumerate(counts)])
    for a in (link, t, radius):
        a.flags.writeable = False
    return link, t, radius


class UserClearance:
    """Distance between one arm's links and the user's body, planned against the user's collision
    geometry (``UpperBody.posed_geoms``: the geoms that collide in the scene, robot frame).

    Args:
        links: the robot's link polylines (``ArmLinkDistance(robot, first_link=0)``).
        body: the user; ``q``: their joint vector now (n_joints,) [rad].
    """

    def __init__(self, links: ArmLinkDistance, body: UpperBody, q: ArrayLike) -> None:
        self.links = links
        g = body.posed_geoms(np.asarray(q, dtype=float)[None])
        kinds = np.array(g.kinds)
        rnd = (kinds == "capsule") | (kinds == "sphere") | (kinds == "cylinder")
        self._a, self._b, self._r = g.a_m[0, rnd], g.b_m[0, rnd], g.size_m[rnd, 0]
        box = kinds == "box"
        self._box_p, self._box_R, self._box_h = g.p_m[0, box], g.R[0, box], g.size_m[box]

    def skin_distance(self, points_m: F64) -> F64:
        """Distance (n,) [m] of points (n, 3) (robot frame) from the user's surface (< 0 inside)."""
        P = np.asarray(points_m, dtype=float)
        ab = self._b - self._a
        t = np.clip(np.einsum("ngk,gk->ng", P[:, None] - self._a[None], ab) / np.maximum(
            np.einsum("gk,gk->g", ab, ab), 1e-12)[None], 0.0, 1.0)
        d_round = np.linalg.norm(P[:, None] - (self._a[None] + t[..., None] * ab[None]), axis=2) - self._r[None]
        local = np.einsum("gkj,ngk->ngj", self._box_R, P[:, None] - self._box_p[None])
        q = np.abs(local) - self._box_h[None]
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=2)
        d_box = outside + np.minimum(q.max(axis=2), 0.0)
        return np.concatenate([d_round, d_box], axis=1).min(axis=1)

    def _link_samples(self, arm: str, q_rad: F64) -> tuple[F64, F64]:
        """Points (m, 3) [m] on ``arm``'s link centre lines at ``q_rad`` (every :data:`LINK_SAMPLE_M`) and
        the radius (m,) [m] of the link each lies on (the gripper segment: its box, then its fingers)."""
        V = self.links.link_points({arm: q_rad})[arm]
        D = V[1:] - V[:-1]
        lengths = [math.sqrt(float(d.dot(d))) for d in D]  # np.linalg.norm of each segment, as written
        link, t, radius = _link_sampling(tuple(max(2, int(length / LINK_SAMPLE_M) + 1) for length in lengths))
        pts = V[link] + t[:, None] * D[link]
        radii = radius.copy()
        tip = link == len(D) - 1  # hand -> tip
        radii[tip] = np.where(t[tip] * lengths[-1] <= GRIPPER_BOX_LENGTH_M, GRIPPER_BOX_RADIUS_M,
                              GRIPPER_FINGER_RADIUS_M)
        return pts, radii

    def arm_distance(self, arm: str, q_rad: F64) -> float:
        """Smallest gap [m] between ``arm``'s links at ``q_rad`` and the user's skin (< 0: overlap): the
        link centre lines' distance minus their radii (:data:`ROBOT_LINK_RADII_M`; the gripper segment: its box, then
        its fingers)."""
        return self.poses_distance(arm, [q_rad])

    def poses_distance(self, arm: str, qs_rad: Sequence[F64]) -> float:
        """Smallest link-skin gap [m] of ``arm`` over the joint vectors ``qs_rad``: every pose's link
        samples in one vectorised distance test (the minimum of :meth:`arm_distance` over the poses)."""
        pts, radii = zip(*(self._link_samples(arm, q) for q in qs_rad), strict=True)
        return float((self.skin_distance(np.concatenate(pts)) - np.concatenate(radii)).min())

    def path_distance(self, arm: str, q0: F64, q1: F64, samples: int = PATH_SAMPLES) -> float:
        """Smallest link-skin distance [m] on the min-jerk joint path of ``arm`` from ``q0`` to ``q1``."""
        return self.poses_distance(arm, [q0 + minimum_jerk(s) * (q1 - q0) for s in np.linspace(0.0, 1.0, samples)])


def gripper_down() -> F64:
    """Gripper z axis pointing down, fingers across (the orientation constraint of §IV-B), robot frame."""
    return np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def to_world(robot: Robot, p_robot_m: ArrayLike) -> F64:
    """A point (3,) [m] of the robot base frame in the world (through ``robot.base_pose()``)."""
    base = robot.base_pose()
    out: F64 = base.R @ np.asarray(p_robot_m, dtype=float) + base.p
    return out


def to_robot(robot: Robot, p_world_m: ArrayLike) -> F64:
    """A world point (3,) [m] in the robot base frame."""
    base = robot.base_pose()
    out: F64 = base.R.T @ (np.asarray(p_world_m, dtype=float) - base.p)
    return out


class StepGoals(NamedTuple):
    """Joint goals (n,) [rad] of the arms that move in one step, and whether IK fell back to position only."""

    q_rad: dict[str, F64]
    position_only: tuple[str, ...]


def step_goals(robot: Robot, step: PlanStep, config: IKConfig) -> StepGoals:
    """IK for the grippers that move in ``step``: pointing down, else position only.

    Raises:
        UnreachableError: a gripper goal is out of reach even without the orientation.
    """
    R_down = robot.base_pose().R @ gripper_down()
    goals: dict[str, F64] = {}
    position_only: list[str] = []
    for name, p in (("left", step.left), ("right", step.right)):
        if p is None:
            continue
        p_world = to_world(robot, p)
        try:
            ik = solve_ik_for_robot(robot, name, p_world, R_down, config=config, raise_on_failure=True)
        except UnreachableError:
            position_only.append(name)
            try:
                ik = solve_ik_for_robot(robot, name, p_world, None, config=config, raise_on_failure=True)
            except UnreachableError as exc:
                raise UnreachableError(f"step {step.step}: {name} gripper cannot reach {np.round(p, 3).tolist()} "
                                       f"(robot frame): {exc}", hint=exc.hint) from None
        goals[name] = np.asarray(ik.q_rad, dtype=float)
    return StepGoals(goals, tuple(position_only))


def path_min_distance(distance: ArmDistance, a: dict[str, F64], b: dict[str, F64],
                      samples: int = PATH_SAMPLES) -> float:
    """Smallest arm distance [m] on ``samples`` points of the min-jerk joint path from ``a`` to ``b``."""
    return min(distance(a["left"] + minimum_jerk(s) * (b["left"] - a["left"]),
                        a["right"] + minimum_jerk(s) * (b["right"] - a["right"]))
               for s in np.linspace(0.0, 1.0, samples))


def safe_schedule(distance: ArmDistance, q_cur: dict[str, F64], ql: F64, qr: F64,
                  margin_m: float) -> tuple[Schedule | None, float]:
    """First order of moves (together, left first, right first) whose joint paths keep ``margin_m``.

    Returns:
        The schedule (None if no order keeps the margin) and the smallest distance on its path [m]
        (of the best order when none keeps the margin).
    """
    end = {"left": ql, "right": qr}
    mid_l = {"left": ql, "right": q_cur["right"]}
    mid_r = {"left": q_cur["left"], "right": qr}
    options: list[tuple[Schedule, list[tuple[dict[str, F64], dict[str, F64]]]]] = [
        ([("left", "right")], [(q_cur, end)]),
        ([("left",), ("right",)], [(q_cur, mid_l), (mid_l, end)]),
        ([("right",), ("left",)], [(q_cur, mid_r), (mid_r, end)])]
    best = 0.0
    for sched, legs in options:
        d = min(path_min_distance(distance, a, b) for a, b in legs)
        best = max(best, d)
        if d >= margin_m:
            return sched, d
    return None, best


class StepMotion(NamedTuple):
    """The planned motion of one step: joint goals of both arms, the order of moves, the smallest arm
    distance on the planned path [m], and the path distances [m] of the goals rejected before it (one per
    move of the left goal)."""

    goals: dict[str, F64]
    schedule: Schedule
    path_min_distance_m: float
    rejected_m: tuple[float, ...]
    #: joint via points (n,) [rad] the named arms go to first (together, one waypoint after the other),
    #: above their start and goal, so that their paths keep USER_CLEARANCE_M from the user (empty:
    #: straight to the goals)
    via: tuple[dict[str, F64], ...] = ()
    #: smallest planned link-skin gap per moving arm [m] (inf without a clearance check)
    user_gap_m: float = float("inf")


def lift_off_skin(robot: Robot, arm: str, q_goal: F64, clearance: UserClearance, config: IKConfig) -> F64:
    """``q_goal``, or the goal's tip raised (gripper down, up to 3 tries) until the arm keeps
    :data:`GOAL_SKIN_GAP_M` from the user's skin."""
    q = q_goal
    R_down = robot.base_pose().R @ gripper_down()
    for _ in range(3):
        gap = clearance.arm_distance(arm, q)
        if gap >= GOAL_SKIN_GAP_M:
            break
        tip = clearance.links.link_points({arm: q})[arm][-1]
        p = to_world(robot, tip + np.array([0.0, 0.0, GOAL_SKIN_GAP_M - gap + 0.002]))
        ik = solve_ik_for_robot(robot, arm, p, R_down, config=config)
        if not ik.converged:  # as step_goals: position only if pointing down is out of reach
            ik = solve_ik_for_robot(robot, arm, p, None, config=config)
        if not ik.converged:
            break
        q = np.asarray(ik.q_rad, dtype=float)
    return q


def plan_via(robot: Robot, arm: str, q_cur: F64, q_goal: F64, clearance: UserClearance,
             config: IKConfig) -> tuple[list[F64], float]:
    """Via points for ``arm`` if its direct joint path comes within :data:`USER_CLEARANCE_M` of the user.

    For each height ``h`` of :data:`VIA_HEIGHTS_M` (gripper down, else position-only IK) tries one via
    (the goal's tip raised by ``h``, or the current tip's), then two (the current tip raised by ``h``,
    then the goal's): lift, cross, descend
    (crossing the user's back from one shoulder to the other goes over the head). Taken when every leg
    keeps the clearance, except that the first and the last may come as close to the user as the pose
    they leave or reach (a shoulder-area pose holds the jacket on the user's shoulder). Returns (the vias,
    empty if the direct path is clear; if nothing keeps the clearance, the candidate with the largest
    gap; that smallest gap [m]).
    """
    at_start, at_goal = clearance.arm_distance(arm, q_cur), clearance.arm_distance(arm, q_goal)
    # a leg may come as close to the user as the pose it leaves or reaches, not closer
    need_first = min(USER_CLEARANCE_M, at_start) - VIA_TOLERANCE_M
    need_last = min(USER_CLEARANCE_M, at_goal) - VIA_TOLERANCE_M
    direct = clearance.path_distance(arm, q_cur, q_goal)
    if direct >= min(need_first, need_last):
        return [], direct
    tips = clearance.links.link_points({arm: q_cur})[arm][-1], clearance.links.link_points({arm: q_goal})[arm][-1]
    R_down = robot.base_pose().R @ gripper_down()

    def raised(p: F64, h: float) -> F64 | None:
        target = to_world(robot, p + np.array([0.0, 0.0, h]))
        ik = solve_ik_for_robot(robot, arm, target, R_down, config=config)
        if not ik.converged:  # as step_goals: position only if pointing down is out of reach
            ik = solve_ik_for_robot(robot, arm, target, None, config=config)
        return np.asarray(ik.q_rad, dtype=float) if ik.converged else None

    best: tuple[list[F64], float] = ([], direct)
    for h in VIA_HEIGHTS_M:
        over_goal = raised(tips[1], h)
        over_start: F64 | None = None
        for k in range(3):
            if k == 1:  # the IK above the start only when the via above the goal alone did not do
                over_start = raised(tips[0], h)
            cand = ([over_goal], [over_start], [over_start, over_goal])[k]
            vias = [v for v in cand if v is not None]
            if len(vias) < len(cand):
                continue
            path = [q_cur, *vias, q_goal]
            legs = [clearance.path_distance(arm, a, b) for a, b in zip(path[:-1], path[1:], strict=True)]
            gap = min(legs)
            middle = legs[1:-1] or [USER_CLEARANCE_M]
            if legs[0] >= need_first and min(middle) >= USER_CLEARANCE_M and legs[-1] >= need_last:
                return vias, gap
            if gap > best[1]:
                best = (vias, gap)
    return best


def hold_pose(robot: Robot, arm: str) -> F64:
    """Joint target (n,) [rad] that holds ``arm`` where it is: its joints, clipped into its limits.

    MuJoCo's joint limits are soft: an arm brought to a limit (IK goals may sit on one) or pulled by the
    jacket rests up to ~1e-4 rad beyond it (measured: right_w1 at -1.57087 against -1.5708 after step 5),
    and :meth:`Robot.move_joints` refuses a target outside the limits, so commanding the read joints back
    ended 10 of 60 quick-bench trials in step 6 with an ``InputError`` (2026-12-22, fourth session).
    """
    a = robot.arm(arm)
    return np.clip(a.q(), a.limits.lower_rad, a.limits.upper_rad)


def plan_step_motion(robot: Robot, plan: JacketPlan, step: PlanStep, goals: StepGoals, distance: ArmDistance,
                     margin_m: float, config: IKConfig, clearance: UserClearance | None = None,
                     along_arm: tuple[str, ...] = ()) -> StepMotion:
    """Order the moves of ``step`` so that the arms keep ``margin_m``; move the left goal away if needed.

    ``along_arm``: arms whose gripper pulls the armhole along the user's arm in this step
    (:data:`~dressbot.tasks.jacket.plan.ALONG_ARM_STEPS`): they take their direct path, no via point
    above the user. A via point 0.15-0.35 m above the goal lifts the armhole that far off the arm it is
    around: the draped jacket's lateral stiffness and the capstan friction of the misaligned ring then
    pass the 15 N limit (traced 2026-12-22, fifth session: true garment forces 15-36 N at the stops in
    steps 5-6). Their goals are still raised off the skin (:func:`lift_off_skin`).

    If no order keeps the margin, the left goal goes ``0.3 k`` of the way towards the step-1 left goal
    (the left shoulder area) and ``0.03 k`` m higher on try ``k`` = 1..``LEFT_ADJUST_TRIES``
    (position-only IK, best effort: its joint vector is used even if not converged).

    Raises:
        SafetyStop: no motion keeps the margin (reason ``min_arm_distance``).
    """
    q_cur = {n: robot.arm(n).q() for n in ("left", "right")}
    ql = goals.q_rad.get("left", hold_pose(robot, "left"))
    qr = goals.q_rad.get("right", hold_pose(robot, "right"))
    schedule, d_path = safe_schedule(distance, q_cur, ql, qr, margin_m)
    rejected: list[float] = []
    while schedule is None and step.left is not None and len(rejected) < LEFT_ADJUST_TRIES:
        rejected.append(d_path)
        tries = len(rejected)
        l_area = np.asarray(plan.steps[0].left, dtype=float)
        frac = min(1.0, 0.3 * tries)
        new_left = step.left + frac * (l_area - step.left) + np.array([0.0, 0.0, 0.03 * tries])
        ik: IKResult = solve_ik_for_robot(robot, "left", to_world(robot, new_left), None, config=config)
        ql = np.asarray(ik.q_rad, dtype=float)
        schedule, d_path = safe_schedule(distance, q_cur, ql, qr, margin_m)
    if schedule is None:
        raise SafetyStop(f"step {step.step}: no arm motion keeps {margin_m} m between the arms "
                         f"(best {d_path:.3f} m)", reason="min_arm_distance")
    final = {"left": ql, "right": qr}
    vias: dict[str, list[F64]] = {}
    gap = float("inf")
    if clearance is not None:
        for name in ("left", "right"):
            if name not in goals.q_rad or np.allclose(final[name], q_cur[name]):
                continue  # an arm without a goal in this step holds where it is
            final[name] = lift_off_skin(robot, name, final[name], clearance, config)
            if name in along_arm:  # the armhole follows the gripper: lifting it would pull it off the arm
                gap = min(gap, clearance.path_distance(name, q_cur[name], final[name]))
                continue
            arm_vias, g = plan_via(robot, name, q_cur[name], final[name], clearance, config)
            gap = min(gap, g)
            if arm_vias:
                vias[name] = arm_vias
    n = max((len(v) for v in vias.values()), default=0)
    waypoints = tuple({a: v[min(k, len(v) - 1)] for a, v in vias.items()} for k in range(n))
    return StepMotion(final, schedule, d_path, tuple(rejected), waypoints, gap)

"""The bi-manual primitives of seed 000 §III-D with explicit grasp / regrasp.

Every primitive begins by grasping (approach with eq. (1) at a constant speed, close the grippers) and
ends by releasing, except pulling, which keeps holding so that the next decision sees whether the glove
is caught (the caught test reads the end-effector force estimate). Controllers (``dressbot.control``):

* pulling: linear constant-velocity waypoints of both grasps to the wrist, tracked with eq. (1)
  (:class:`~dressbot.control.ResolvedRateController`);
* angle alignment: the left arm holds the wrist opening still (eq. (1)); the right arm runs eq. (2) in
  the hand frame (x, y -> 0, z force -> f_z,d; :class:`~dressbot.control.HybridForcePosition`);
* base-to-tip: both arms run eq. (4) antagonistically (F_d = [0, 0, +4] N right, [0, 0, -4] N left)
  along the image-space plan deprojected to the target finger's plane (PBVS;
  :class:`~dressbot.control.HybridForceVision`); ``vision_only`` sets K2 = 0.

All of them map the task-space velocity to joints with eq. (3), ``qd = J^+ V``, holding the start
orientation. The glove responds only to these motions (the world advances it,
``garments.glove_coupling``). Base-to-tip's feature and its end are perceived in rendered frames
(``GlovePerception.opening_feature``); truth reaches a primitive only in the named ground-truth
ablation, through the counted oracle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.control import HybridForcePosition, HybridForceVision
from dressbot.core.errors import PlanningError
from dressbot.perception.glove_features import across_direction, project_capsule
from dressbot.planning.image_planner import ImagePlannerConfig, OpeningObject, plan_opening_path
from dressbot.sim.interfaces import GraspStatus
from dressbot.tasks.glove.backend import ARMS
from dressbot.tasks.glove.perception import NAMES
from dressbot.tasks.glove.world import (
    DECISION_FORCE_SAMPLES,
    JAW_REACH_ALONG_M,
    REACHED_M,
    SIDE_APPROACH_M,
    GloveWorld,
)

F64 = NDArray[np.float64]
FEATURE_NOISE_M = 0.002  # PBVS feature noise of the ground-truth ablation only (depth camera at ~0.6 m) [m]
#: base-to-tip ends when the opening, seen in the image, has passed this far over the target fingertip,
#: within ENTRY_SEEN_LATERAL_M of its axis, in ENTRY_SEEN_FRAMES consecutive feature frames [m, m, frames].
#: The lateral bound is the arithmetic of the tip: a glove finger's opening passes a tip of radius rho only
#: within r + compliance - rho of its axis (5.3-5.5 mm with the nominal glove sizes and the fitted 4.9 mm
#: compliance), so an opening seen farther off the axis at the tip slid past beside it (was 10 mm, which
#: accepted dev seed 2's middle opening arriving 6.5 mm off the axis)
ENTRY_SEEN_M = 0.003
ENTRY_SEEN_LATERAL_M = 0.005
ENTRY_SEEN_FRAMES = 2
#: an image feature farther than this from the proprioceptive prediction is rejected (validation gate;
#: the prediction's error was 5-10 mm median on the first recorded trials) [m]
FEATURE_GATE_M = 0.03
OPENING_CLEARANCE_M = 0.005  # opening object half-width beyond the glove finger radius [m]
PRE_GOAL_M = 0.015  # the planned path ends this far beyond the target fingertip, on its axis [m]
#: grasps on top of the hand come down to this height above the skeleton point they take (hand frame y)
#: [m]: the glove's palm end onto the glove's back (palm box half-thickness 15 mm + 5 mm), a glove
#: fingertip onto the top of the finger (finger radius <= 10 mm + 5 mm); the open jaws span +-51 mm along
#: the hand there, so at the axis height they pressed into the fingers (issue 12; our choice)
PALM_END_GRASP_HEIGHT_M = 0.02
FINGERTIP_GRASP_HEIGHT_M = 0.015
#: a perceived glove fingertip farther than this below the hand's plane does not lie on a finger in the
#: plane (the finger radius, <= 10 mm): it lies on the thumb (24-47 mm palmar of the plane) or hangs free,
#: and its grasp comes down to FINGERTIP_GRASP_HEIGHT_M above the perceived tip itself [m]
BELOW_PLANE_M = 0.01
#: a side-approached fingertip grasp keeps this far from the hand's capsules (the closed jaws' half
#: width and a margin; our choice), moving out along its approach by at most MAX_CLEARING_SHIFT_M [m]
HAND_CLEARANCE_M = 0.015
MAX_CLEARING_SHIFT_M = 0.025
#: the open jaws' tips keep this far from the hand on a side approach: their half-thickness (5 mm,
#: robots/baxter.py) and 3 mm (our choice) [m]
JAW_CLEARANCE_M = 0.008
#: an opening perceived within ENTRY_SEEN_LATERAL_M plus this of a hand finger's axis is around that finger
#: and held by it (base-to-tip's dead reckoning; the perceived opening's lateral error, a few mm) [m]
HELD_ON_FINGER_MARGIN_M = 0.005
#: pulling carries the grasps at most this far past the wrist, onto the forearm, so that the opening
#: trailing them by the fabric's stretch reaches the wrist (``GloveWorld.held_opening_lag_m``; the
#: caught threshold's 2 x 5 N over the catalogue 600 N/m is 17 mm) [m]
PULL_PAST_M = 0.025
#: time the held opening is kept still after a backtrack (the fabric settles) [s]
BACKTRACK_SETTLE_S = 1.0


# ---------------------------------------------------------------- primitives
@dataclass
class PrimitiveOutcome:
    """What a primitive did (for logs and the trial record)."""

    primitive: str
    component: str
    ok: bool
    reason: str
    duration_s: float
    #: base-to-tip: what the world's glove did (scoring only; None for the other primitives)
    true_ok: bool | None = None
    true_reason: str = ""


def pulling(world: GloveWorld, c11_perceived: F64, stop_when_caught: bool = True,
            backtrack_check: Any = None) -> PrimitiveOutcome:
    """Base-to-base: grasp both sides of the wrist opening, move both grasps to the wrist, eq. (1).

    Args:
        world: the trial's world.
        c11_perceived: perceived wrist opening centre (3,) [m].
        stop_when_caught: stop when an estimated end-effector force exceeds the caught threshold (ours);
            baseline 1 pulls on and only stops at the goal or the safety limit.
        backtrack_check: optional ``callable(world) -> bool`` evaluated at ``baseline2_check_hz``; True stops the pull
            (baseline 2 backtracks then).
    """
    cfg = world.cfg
    c = cfg.control
    t0 = world.t
    if world.mode != "pull":
        world.release()
        world.grasp(world.wrist_grasp_points(c11_perceived))
        world.mode = "pull"
    wrist_depth = float(world.hand.root.length_m)
    path = _HeldOpeningPath(world, wrist_depth)
    goal = path(1.0)
    T = path.distance_m / c.pull_speed_m_s
    t_start = world.t
    k = 0
    recent: list[float] = []
    while True:
        tau = min(1.0, (world.t - t_start) / max(T, 1e-6))
        _move_held_opening(world, path(tau))
        k += 1
        if tau >= 1.0 and all(np.linalg.norm(goal[a] - world.tip(a)) < REACHED_M for a in ARMS):
            # the opening trails the grasps by the stretch of the fabric between them: the grasps go on
            # past the wrist (onto the forearm) until the opening they pull is at it (at most PULL_PAST_M)
            s_mid = float(world.hand.root_coordinate(0.5 * (world.tip("left") + world.tip("right"))))
            beyond = min(world.held_opening_lag_m(), PULL_PAST_M)
            if s_mid - beyond >= wrist_depth - REACHED_M:
                return PrimitiveOutcome("pulling", "wrist", True, "reached the wrist", world.t - t0)
            path = _HeldOpeningPath(world, wrist_depth + beyond)
            goal = path(1.0)
            T = path.distance_m / c.pull_speed_m_s
            t_start = world.t
            continue
        # the caught test of the decisions (GloveWorld.ee_force_n: the larger arm's 0.2 s average), on the
        # pull's own samples; was: the 0.2 s average of the larger arm's sample at each step, which reads
        # higher with two noisy arms, so a pull stopped as caught was not caught to the decision after it
        recent.append(world.ee_force_n(DECISION_FORCE_SAMPLES))
        if (stop_when_caught and len(recent) >= DECISION_FORCE_SAMPLES
                and recent[-1] > cfg.conditions.caught_force_n):
            return PrimitiveOutcome("pulling", "wrist", False, "caught (force > threshold)", world.t - t0)
        if (backtrack_check is not None and k % max(1, int(c.rate_hz / cfg.baseline2_check_hz)) == 0
                and backtrack_check(world)):
            return PrimitiveOutcome("pulling", "wrist", False, "pulling criteria failed", world.t - t0)
        if world.t - t_start > T + c.primitive_timeout_s:
            return PrimitiveOutcome("pulling", "wrist", False, "timeout", world.t - t0)


class _HeldOpeningPath:
    """Where the two grasps holding the wrist opening go as the opening moves along the hand.

    The opening's centre moves along the root axis at constant speed (seed 000 §III-C: linear, constant
    velocity); sideways each grasp follows the hand's outline (:meth:`GloveWorld.wrist_grasp_points` at
    the centre's depth), so its jaws stay beside the hand where the hand is wider or narrower than at
    the start (a straight line from the knuckles to the wrist cut through the little finger). The grasps'
    offset from those points at the start fades out along the way. Our choice (issue 12).
    """

    def __init__(self, world: GloveWorld, goal_depth_m: float) -> None:
        self.world = world
        root = world.hand.root
        self.start = {a: world.tip(a) for a in ARMS}
        self.s0 = float(world.hand.root_coordinate(0.5 * (self.start["left"] + self.start["right"])))
        self.s1 = goal_depth_m
        on_axis = world.wrist_grasp_points(root.point_at_depth(self.s0), jaws_open=False)
        self.offset = {a: self.start[a] - on_axis[a] for a in ARMS}
        self.distance_m = abs(self.s1 - self.s0)

    def __call__(self, tau: float) -> dict[str, F64]:
        c = self.world.hand.root.point_at_depth(self.s0 + tau * (self.s1 - self.s0))
        pts = self.world.wrist_grasp_points(c, jaws_open=False)  # the jaws are closed on the cuff
        return {a: pts[a] + (1.0 - tau) * self.offset[a] for a in ARMS}


def _held_opening_path(world: GloveWorld, goal_depth_m: float) -> _HeldOpeningPath:
    return _HeldOpeningPath(world, goal_depth_m)


def _move_held_opening(world: GloveWorld, p_desired: dict[str, F64]) -> None:
    """One control step of both arms holding the wrist opening towards ``p_desired`` [m], eq. (1)."""
    for a in ARMS:
        world.command_position(a, p_desired[a])
    world.tick()


def backtrack(world: GloveWorld, distance_m: float) -> None:
    """Move both grasps back (towards the fingertips) by ``distance_m`` with eq. (1), then hold them still
    while the fabric settles (the world's glove resettles its free fingers after the backward move)."""
    c = world.cfg.control
    s_now = float(world.hand.root_coordinate(0.5 * (world.tip("left") + world.tip("right"))))
    path = _HeldOpeningPath(world, s_now - distance_m)
    T = distance_m / c.pull_speed_m_s
    t0 = world.t
    while world.t - t0 < T + BACKTRACK_SETTLE_S:
        tau = min(1.0, (world.t - t0) / T)
        _move_held_opening(world, path(tau))


def angle_alignment(world: GloveWorld, c11: F64, c12: F64) -> PrimitiveOutcome:
    """Left holds the wrist opening; right grasps the finger area opposite it and runs eq. (2)."""
    c = world.cfg.control
    t0 = world.t
    if world.mode != "pull":
        world.release()
        world.grasp({"left": world.wrist_grasp_points(c11)["left"]})
    else:
        world.open_gripper("right")
    world.mode = "angle"
    # from above, onto the glove's back (the palm end lies on the hand axis, between the fingers)
    world.grasp({"right": world.above_hand(c12, PALM_END_GRASP_HEIGHT_M)})
    # eq. (2)'s local frame: the hand frame with its origin raised to the grasp height, so that
    # p_x,d = p_y,d = 0 keeps the gripper over the hand axis on the glove's back, not in the hand
    wrist = world.hand.root.base_array + PALM_END_GRASP_HEIGHT_M * world.hand.R[:, 1]
    left_hold = world.tip("left")
    # seed 000, eq. (2): V_local = K [p_x,d - p_x, p_y,d - p_y, f_z,d - f_z] with p_x,d = p_y,d = 0 (hand frame)
    eq2 = HybridForcePosition(gain_position_per_s=c.k_angle_position_per_s,
                              gain_force_m_per_n_s=c.k_angle_force_m_per_ns,
                              gain_orientation_per_s=c.k_orientation_per_s, max_speed_m_s=c.max_speed_m_s,
                              damping=c.pinv_damping)
    right = world.arms["right"]
    settled = 0.0
    while world.t - t0 < c.primitive_timeout_s:
        pose = right.tip_pose()
        f_applied = world.applied_force("right")
        p_local = world.hand_local(pose.p - wrist)
        f_local = world.hand_local(f_applied)
        world.command_joints("right", eq2.command(right.jacobian(), pose.p, pose.R, world.hand.R, wrist, f_applied,
                                                  c.angle_force_n, world.R_hold["right"]))
        world.command_position("left", left_hold)  # eq. (1) holds the left grasp still
        world.tick()
        ok_lat = float(np.linalg.norm(p_local[:2])) < 0.004
        ok_f = abs(f_local[2] - c.angle_force_n) < 0.75
        settled = settled + world.dt if (ok_lat and ok_f) else 0.0
        if settled >= 0.5:
            world.release()
            return PrimitiveOutcome("angle_alignment", "wrist", True, "aligned and stretched", world.t - t0)
    world.release()
    return PrimitiveOutcome("angle_alignment", "wrist", False, "timeout", world.t - t0)


@dataclass(frozen=True)
class PlannedPath:
    """A base-to-tip plan: image waypoints, their 3-D PBVS targets and the path length [px]."""

    waypoints_px: F64
    waypoints_world: F64
    length_px: float


def plan_base_to_tip(world: GloveWorld, finger: int, c1: F64, on_finger: int | None) -> PlannedPath:
    """Plan the opening object's image path from the opening ``c1`` to hand finger ``finger``'s tip.

    When the opening lies on a hand finger (``on_finger``) and the object collides there (fingers are
    close near the knuckles), the plan starts at the first collision-free point along that finger
    towards its tip; the motion along the finger is prepended (the finger itself is inside the opening).
    """
    view, hand = world.perception.view, world.hand
    target = hand.fingers[finger]
    st = project_capsule(view, target)
    across = across_direction(st)
    mask = world.perception.obstacle_mask()
    px_per_m = view.pixels_per_m(target.tip_array)
    radius = world.perception.finger_radii_m[finger] + OPENING_CLEARANCE_M
    offset = across * radius * px_per_m
    # plan to a point just beyond the fingertip on its axis; the last leg pushes the opening onto the tip
    pre_goal = target.tip_array - PRE_GOAL_M * target.axis
    goal = view.project(pre_goal)[0]
    tip_px = view.project(target.tip_array)[0]
    start = view.project(c1)[0]
    prefix: list[F64] = []
    obj = OpeningObject(mask, offset)
    if not obj.valid(*start):
        found = None
        if on_finger is not None:  # slide along the finger the opening is on, towards its tip
            cap = hand.fingers[on_finger]
            d = float(np.clip((c1 - cap.tip_array) @ cap.axis, 0.0, cap.length_m))
            for dd in np.linspace(d, -0.03, 40):
                q = view.project(cap.point_at_depth(float(dd)))[0]
                if obj.valid(*q):
                    found = q
                    break
        else:  # an opening lying on the hand (not around it) is lifted to the nearest free image point
            for r in np.arange(1.0, 60.0, 1.0):
                for ang in np.linspace(0.0, 2 * np.pi, 24, endpoint=False):
                    q = start + r * np.array([np.cos(ang), np.sin(ang)])
                    if obj.valid(*q):
                        found = q
                        break
                if found is not None:
                    break
        if found is None:
            raise PlanningError("base-to-tip: no collision-free start for the opening object")
        prefix = [start]
        start = found
    pcfg = world.cfg.planner
    ipc = ImagePlannerConfig(planner=pcfg.planner, iterations=pcfg.iterations, range_px=pcfg.range_px,
                             validity_resolution=pcfg.validity_resolution, refine_iterations=pcfg.refine_iterations)
    path = plan_opening_path(mask, start, goal, offset, ipc, seed=world.seed * 7 + finger)
    wps = np.vstack([*prefix, path.waypoints_px, tip_px[None, :]]) if prefix else np.vstack(
        [path.waypoints_px, tip_px[None, :]])
    length = float(np.sum(np.linalg.norm(np.diff(wps, axis=0), axis=1)))
    return PlannedPath(wps, _deproject_to_finger_plane(world, finger, wps), length)


def _deproject_to_finger_plane(world: GloveWorld, finger: int, uv: F64) -> F64:
    """Intersect the camera rays of pixels (n, 2) with the plane of the target finger [m].

    The plane contains hand finger ``finger``'s axis, and its normal is the hand's dorsal axis (y) made
    perpendicular to that axis. For the four fingers this is the hand's plane; the thumb lies up to 5 cm
    palmar of it, and waypoints on the hand's plane there would be PBVS targets the opening (on the
    thumb) cannot reach: eq. (4)'s vision term would then pull against its force term until the forces
    balance at ``K1 e / K2`` (about 10 N for 5 cm), which is what stopped most MuJoCo trials at 15 N.
    """
    K, T = world.perception.view.K, world.perception.view.T_world_camera
    o = T[:3, 3]
    cap = world.hand.fingers[finger]
    a = cap.axis
    n = world.hand.R[:, 1] - float(world.hand.R[:, 1] @ a) * a
    n = n / float(np.linalg.norm(n))
    p0 = cap.base_array
    out = []
    for u, v in uv:
        ray_c = np.array([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], 1.0])
        ray = T[:3, :3] @ ray_c
        s = float((p0 - o) @ n) / float(ray @ n)
        out.append(o + s * ray)
    return np.array(out)


def opening_from_grasps(wrist_grasp_m: F64, tip_grasp_m: F64, glove_finger_length_m: float) -> F64:
    """Proprioceptive estimate of a held glove finger's opening (3,) [m]: the finger taut between the
    grasps (eq. (4) pulls them apart), so its opening lies ``glove_finger_length_m`` (the fabric from the
    fingertip grasp to the opening, perceived when the grasps closed) from the fingertip grasp towards the
    wrist grasp (at most at the wrist grasp)."""
    d = wrist_grasp_m - tip_grasp_m
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        return tip_grasp_m.copy()
    return tip_grasp_m + min(glove_finger_length_m, n) * d / n


def fingertip_grasp_point(world: GloveWorld, c_i2: F64) -> F64:
    """Where base-to-tip's right gripper closes on the glove fingertip perceived at ``c_i2`` (3,) [m].

    A fingertip lying on a finger in the hand's plane is taken :data:`FINGERTIP_GRASP_HEIGHT_M` above the
    plane (the height from the hand, whose pose is known; perception errs in height by a few mm, and the
    open jaws' proximal finger must clear the finger). A fingertip perceived more than
    :data:`BELOW_PLANE_M` below the plane is taken that height above the perceived tip: from the plane the
    coupling's 30 mm reach (``GloveCoupling.ABOVE_M``) missed the glove thumb lying on the thumb or hanging
    below it (dev seeds 2 and 5: perceived 73 mm, truly 84 mm below the plane; 9-13 misses per trial)."""
    y = world.hand.R[:, 1]
    below = -float((c_i2 - world.hand.root.base_array) @ y)
    p = world.above_hand(c_i2, FINGERTIP_GRASP_HEIGHT_M)
    return p - below * y if below > BELOW_PLANE_M else p


def _over_tip(target: Any, xi: F64) -> tuple[float, float]:
    """How far the opening centre ``xi`` (3,) [m] is past the target fingertip onto the finger, and how far
    off its axis [m, m]."""
    over = float((xi - target.tip_array) @ target.axis)
    return over, float(np.linalg.norm((xi - target.tip_array) - over * target.axis))


def _look_at_opening(world: GloveWorld, finger: int, target: Any) -> bool:
    """The reckoned opening is over the tip but no frame has shown it: the right gripper (which hides it
    from the torso camera while it holds the glove fingertip) lets go and parks, the left keeps the glove's
    base, and a new frame is taken. Whether the image shows the opening over the tip
    (:data:`ENTRY_SEEN_M`, :data:`ENTRY_SEEN_LATERAL_M`); a frame without it is not an entry."""
    world.open_gripper("right")
    world.hold(world.cfg.control.grasp_time_s)
    world.leave(["right"])
    xi = world.perception.opening_feature(finger)
    if xi is None:
        return False
    over, lateral = _over_tip(target, xi)
    return over >= ENTRY_SEEN_M and lateral <= ENTRY_SEEN_LATERAL_M


def fingertip_approach(world: GloveWorld, c_i1: F64, c_i2: F64) -> F64 | None:
    """The side from which base-to-tip's right gripper comes in to a glove fingertip perceived at ``c_i2``
    (3,) [m] (``GloveWorld.grasp``'s ``from_side``): None (from above) for a tip on a finger in the hand's
    plane; for a tip perceived more than :data:`BELOW_PLANE_M` below the plane (the glove thumb under the
    thumb, or hanging below the hand), the direction the glove finger points (opening -> tip) in the
    hand's plane. Straight down onto such a tip the gripper passed through the thumb or a finger above it
    (fourth session: dev seed 14 and held-out 1000/1001 stopped at 16-20 N of robot-hand contact)."""
    y = world.hand.R[:, 1]
    if -float((c_i2 - world.hand.root.base_array) @ y) <= BELOW_PLANE_M:
        return None
    u = c_i2 - c_i1
    u = u - float(u @ y) * y
    n = float(np.linalg.norm(u))
    return u / n if n > 1e-6 else None


def clear_of_hand(world: GloveWorld, p_world_m: F64, side: F64) -> F64:
    """A side-approached grasp point ``p_world_m`` (3,) [m] moved out along ``side`` (unit, away from the
    hand) until it is :data:`HAND_CLEARANCE_M` from every capsule of the (known) hand, by at most
    :data:`MAX_CLEARING_SHIFT_M` (the gripper still closes on the glove fingertip's fabric: the coupling's
    reach is 30 mm). A perceived glove thumb tip lying under a fingertip put the grasp inside the finger
    (dev seed 14: the index tip, 15 N)."""
    caps = (world.hand.root, *world.hand.fingers)
    for shift in np.arange(0.0, MAX_CLEARING_SHIFT_M + 1e-9, 0.0025):
        q = p_world_m + shift * side
        if min(float(c.surface_distance_m(q[None, :])[0]) for c in caps) >= HAND_CLEARANCE_M:
            return q
    return p_world_m + MAX_CLEARING_SHIFT_M * side


def holding_finger(world: GloveWorld, c1_world_m: F64) -> int | None:
    """The hand finger around which the opening perceived at ``c1_world_m`` (3,) [m] sits, holding it off
    the line between base-to-tip's grasps: the finger whose axis passes within :data:`ENTRY_SEEN_LATERAL_M`
    (an opening around a finger lies within ``r + compliance - rho`` of its axis) plus
    :data:`HELD_ON_FINGER_MARGIN_M` of it (the nearest), or None (it lies beside the fingers, on the palm
    or hangs free)."""
    r = ENTRY_SEEN_LATERAL_M + HELD_ON_FINGER_MARGIN_M
    best, best_d = None, r
    for k, cap in enumerate(world.hand.fingers):
        d = float(cap.surface_distance_m(c1_world_m[None, :])[0]) + cap.radius_m  # distance to the axis
        if d <= best_d:
            best, best_d = k, d
    return best


def in_front_of_tip(world: GloveWorld, finger: int, p_world_m: F64) -> bool:
    """Whether ``p_world_m`` (3,) [m] lies beyond hand finger ``finger``'s tip (off the finger, ahead of it)."""
    cap = world.hand.fingers[finger]
    return float((p_world_m - cap.tip_array) @ cap.axis) < 0.0


def wrist_grasp_edge(world: GloveWorld, finger: int, c_i1: F64) -> str:
    """Which lateral edge of the cuff base-to-tip's wrist gripper holds (the key of
    :meth:`GloveWorld.wrist_grasp_points`: "left" the hand's +x (thumb) side, "right" its -x side): the edge
    on the side of the hand where hand finger ``finger``'s tip lies; for a tip within its radius of the
    hand's axis (the middle finger), the side towards which the opening perceived at ``c_i1`` (3,) [m]
    must move (+x on a tie).

    Eq. (4) gives both arms the same visual term, so the wrist gripper moves sideways with the opening.
    Held at the +x edge while the opening had to go towards the ring or little finger, it was driven into
    the palm's side at the thumb's base and stayed there, pressed with 3.3-5.8 N of MuJoCo contact for the
    whole primitive (dev seeds 7 and 14, traced): the contact supplied eq. (4)'s F_d = 4 N towards the
    wrist instead of the fabric. And an opening off its finger settles on the line between the two grasps
    (``garments.glove.FingerManipulation``): from the far edge that line crossed the hand, and the fabric
    pulled the opening 30-70 mm across, beside the target (dev 2, 7, 14). From the target's side the line
    runs along the target finger and the visual term moves the gripper away from the hand (our choice;
    seed 000 does not say which side of the cuff its wrist gripper takes)."""
    x = world.hand.R[:, 0]
    tip = world.hand.fingers[finger]
    lateral = float((tip.tip_array - world.hand.root.base_array) @ x)
    if abs(lateral) <= tip.radius_m:
        lateral = float((tip.tip_array - c_i1) @ x)
    return "left" if lateral >= 0.0 else "right"


def _hand_distance_m(world: GloveWorld, points_m: F64) -> float:
    """Smallest distance of points (n, 3) [m] from the surface of the (known) hand's capsules [m]."""
    caps = (world.hand.root, *world.hand.fingers)
    return min(float(np.min(c.surface_distance_m(points_m))) for c in caps)


def clear_side_approach(world: GloveWorld, p_world_m: F64, side: F64) -> tuple[F64, F64] | None:
    """A side approach to the glove fingertip grasp ``p_world_m`` (3,) [m] that keeps clear of the hand:
    the grasp point moved out by :func:`clear_of_hand` and the direction (unit, in the hand's plane), or
    None when there is none.

    Tried in order: ``side`` (the glove finger's direction, :func:`fingertip_approach`), then turned about
    the hand's dorsal axis by +-30, +-60, +-90 deg. A direction is clear when the grasp point and the way in
    (the gripper's centre over :data:`~dressbot.tasks.glove.world.SIDE_APPROACH_M`, every 5 mm) keep
    :data:`HAND_CLEARANCE_M` from every hand capsule and the open jaws' tips
    (:data:`~dressbot.tasks.glove.world.JAW_REACH_ALONG_M` either way along the hand) keep
    :data:`JAW_CLEARANCE_M`. Dev seed 14 (traced): a stale estimate of the glove thumb's tip (23 s old) put
    the grasp inside the middle finger, 16 mm below the plane; the straight way in along the thumb's
    direction went into the middle fingertip (15.8 N, a safety stop)."""
    y, z = world.hand.R[:, 1], world.hand.R[:, 2]
    jaws = np.array([JAW_REACH_ALONG_M * z, -JAW_REACH_ALONG_M * z])
    way = np.arange(0.0, SIDE_APPROACH_M + 1e-9, 0.005)
    for deg in (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0):
        a = np.radians(deg)
        u = np.cos(a) * side + np.sin(a) * np.cross(y, side)
        u = u - float(u @ y) * y
        u = u / float(np.linalg.norm(u))
        q = clear_of_hand(world, p_world_m, u)
        centres = q[None, :] + way[:, None] * u[None, :]
        if _hand_distance_m(world, centres) < HAND_CLEARANCE_M - 1e-9:
            continue
        tips = (centres[:, None, :] + jaws[None, :, :]).reshape(-1, 3)
        if _hand_distance_m(world, tips) < JAW_CLEARANCE_M:
            continue
        return q, u
    return None


def base_to_tip(world: GloveWorld, finger: int, c11: F64, c_i1: F64, c_i2: F64,
                plan: PlannedPath, vision_only: bool = False) -> PrimitiveOutcome:
    """Grasp the glove base (left, on the cuff's edge :func:`wrist_grasp_edge` chooses) and the glove
    fingertip (right; from the side along :func:`clear_side_approach` for a tip below the hand's plane);
    drive the opening along the plan with the bi-manual hybrid force-vision controller, eq. (4)
    (``vision_only``: K2 = 0).

    The visual feature ``xi`` is the held glove finger's opening segmented in a rendered frame at
    ``feature_rate_hz`` (held between frames). The right arm, holding the glove fingertip above the
    hand, often hides the opening from the torso camera; a frame that does not show it falls back
    (counted), and so does a segmentation farther than :data:`FEATURE_GATE_M` from it, to dead
    reckoning: the last image estimate moved by the change of the proprioceptive estimate
    :func:`opening_from_grasps` since that frame (the glove finger taut between the two grasps under
    eq. (4)'s antagonistic tension, the fabric length perceived when the grasps closed), keeping that
    frame's offset from the grasp line only while a hand finger holds the opening there
    (:func:`holding_finger`, until :func:`in_front_of_tip`) or the frame was taken under tension;
    otherwise the grasp-line estimate itself. The primitive
    ends when the opening *seen in the image* has passed over the target fingertip (:data:`ENTRY_SEEN_M`,
    within :data:`ENTRY_SEEN_LATERAL_M` of its axis) in :data:`ENTRY_SEEN_FRAMES` feature frames; when
    only the reckoned estimate says so, the right arm lets go and moves out of the camera's view and a
    new frame decides (:func:`_look_at_opening`); or when a gripper no longer holds fabric, or on the
    timeout. What truly happened (the world's fingertip entries) goes into the outcome's ``true_ok`` /
    ``true_reason`` for scoring only.
    """
    c = world.cfg.control
    t0 = world.t
    world.release()
    side = fingertip_approach(world, c_i1, c_i2)
    tip_grasp = fingertip_grasp_point(world, c_i2)
    name = NAMES[finger + 1]
    if side is not None:
        way_in = clear_side_approach(world, tip_grasp, side)
        if way_in is None:
            # no way to the perceived glove fingertip clear of the hand: it is likely stale (kept from an
            # earlier frame while hidden); the next decision perceives again
            world.perception.forget(name)
            return PrimitiveOutcome("base_to_tip", name, False, "no grasp clear of the hand", world.t - t0, False,
                                    "no grasp clear of the hand")
        tip_grasp, side = way_in
    wrist_grasp = world.wrist_grasp_points(c11)[wrist_grasp_edge(world, finger, c_i1)]
    held = world.grasp({"left": wrist_grasp, "right": tip_grasp},
                       from_side=None if side is None else {"right": side})
    world.mode = "finger"
    if not held:
        world.release()
        # nothing where the glove fingertip was perceived: an estimate kept from an earlier frame is stale
        world.perception.forget(name)
        return PrimitiveOutcome("base_to_tip", name, False, "grasp missed", world.t - t0, False, "grasp missed")
    entries_before = len(world.oracle.entries_for_evaluation())
    wps = plan.waypoints_world
    idx = 1 if len(wps) > 1 else 0
    f_d = {"right": np.array([0.0, 0.0, c.tension_force_n]), "left": np.array([0.0, 0.0, -c.tension_force_n])}
    # seed 000, eq. (4): V_local = K1 (P_xi,d - P_xi) + K2 (F_d - F); eq. (3): qd = J^+ V_global
    eq4 = HybridForceVision(gain_vision_per_s=c.k_vision_per_s,
                            gain_force_m_per_n_s=0.0 if vision_only else c.k_force_m_per_ns,
                            gain_orientation_per_s=c.k_orientation_per_s, max_speed_m_s=c.max_speed_m_s,
                            damping=c.pinv_damping)
    target = world.hand.fingers[finger]
    perception = world.perception
    period = max(1, int(round(c.rate_hz / c.feature_rate_hz)))
    # the fabric between the fingertip grasp and the opening, as perceived when the grasps closed
    down = FINGERTIP_GRASP_HEIGHT_M * world.hand.R[:, 1]  # the held fabric lies this far below the grasp point
    xi_seen = np.asarray(c_i1, dtype=float).copy()  # the last image estimate (the decision's frame)
    length_m = float(np.linalg.norm(world.tip("right") - down - xi_seen))

    def from_grasps() -> F64:
        return opening_from_grasps(world.tip("left"), world.tip("right") - down, length_m)

    # dead reckoning while the opening is hidden: the last image estimate moved with the grasps since it
    # was taken, keeping the offset from the grasp line the image showed (the grasp line alone put the
    # opening where eq. (4) steered it, onto the finger axis), as long as something holds it there: a
    # hand finger it is around, until the reckoned opening has come off in front of that finger's tip, or
    # the tensioned fabric itself when the frame was taken during the primitive. Otherwise (the
    # decision's frame, taken before the grasps, of an opening around no finger; or one that came off)
    # the fabric straightens between the grasps and the reckoning is the grasp line itself (traced on dev
    # seeds 2, 7, 14: the opening settled on that line within 1 s, 30-70 mm from the kept offset)
    pred_at_seen = from_grasps()
    holder = holding_finger(world, xi_seen)

    def reckon(predicted: F64) -> F64:
        nonlocal holder
        r = xi_seen + (predicted - pred_at_seen)
        if holder is not None and in_front_of_tip(world, holder, r):
            world.event("feature", f"reckoned opening off the {NAMES[holder + 1]} finger's tip: on the grasp line")
            holder = None
        return r if holder is not None or offset_free else predicted

    offset_free = False  # the decision's frame: an offset only while a finger holds it
    xi, from_image = xi_seen.copy(), True
    seen_over = reckoned_over = 0
    reason, ok = "timeout", False
    k = 0
    while world.t - t0 < c.primitive_timeout_s:
        if not all(world.arms[a].grasp_status() is GraspStatus.HOLDING for a in ARMS):
            reason = "a gripper lost the glove"
            break
        if k % period == 0:
            new = perception.opening_feature(finger)
            predicted = from_grasps()
            reckoned = reckon(predicted)
            if new is not None and world.cfg.perception == "ground_truth":
                new = new + world.rng_feature.normal(0.0, FEATURE_NOISE_M, size=3)
            elif new is not None and float(np.linalg.norm(new - reckoned)) > FEATURE_GATE_M:
                new = None  # not the held opening (the thumb's red paint matches Baxter's links)
            from_image = new is not None
            if new is None:
                perception.fallbacks["feature_from_grasps"] += 1
                xi = reckoned
            else:
                xi = xi_seen = new
                pred_at_seen = predicted
                holder = holding_finger(world, new)
                offset_free = holder is None  # seen under tension: the image's offset is the fabric's
            over, lateral = _over_tip(target, xi)
            entered = over >= ENTRY_SEEN_M and lateral <= ENTRY_SEEN_LATERAL_M
            # only the image says that the opening is over the tip; the reckoned estimate only asks to look
            seen_over = seen_over + 1 if (entered and from_image) else 0
            reckoned_over = reckoned_over + 1 if (entered and not from_image) else 0
            if seen_over >= ENTRY_SEEN_FRAMES:
                reason, ok = "opening perceived over its fingertip", True
                break
            if reckoned_over >= ENTRY_SEEN_FRAMES:
                ok = _look_at_opening(world, finger, target)
                reason = ("opening seen over its fingertip (right arm moved out of view)" if ok
                          else "opening not seen over its fingertip (right arm moved out of view)")
                break
        elif not from_image:  # between frames the reckoned estimate follows the grasps
            xi = reckon(from_grasps())
        k += 1
        while idx < len(wps) - 1 and np.linalg.norm(wps[idx] - xi) < c.waypoint_tol_m:
            idx += 1
        goal = wps[idx]
        if idx == len(wps) - 1:  # at the last waypoint push the opening onto the tip, along the finger
            goal = target.tip_array + 0.01 * target.axis
        for a in ARMS:
            arm = world.arms[a]
            pose = arm.tip_pose()
            world.command_joints(a, eq4.command(arm.jacobian(), pose.R, world.hand.R, xi, goal,
                                                world.applied_force(a), f_d[a], world.R_hold[a]))
        world.tick(float(np.linalg.norm(wps[-1] - xi)))
    world.release()
    out = PrimitiveOutcome("base_to_tip", name, ok, reason, world.t - t0)
    # scoring only: what the world's glove did during this primitive
    entries = world.oracle.entries_for_evaluation()[entries_before:]
    if not entries:
        out.true_ok, out.true_reason = False, "no fingertip entry"
    else:
        e = entries[-1]
        if e.finger != finger:
            out.true_ok, out.true_reason = False, (f"the grasp held the {NAMES[e.finger + 1]} glove finger, which "
                                                   f"went over the {NAMES[e.entered + 1]} finger")
        elif e.entered == finger:
            out.true_ok, out.true_reason = True, f"opening around its fingertip (topology changed: {list(e.changed)})"
        else:
            out.true_ok, out.true_reason = False, f"opening went over the wrong finger ({NAMES[e.entered + 1]})"
    return out

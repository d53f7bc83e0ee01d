"""The bi-manual primitives of seed 000 §III-D with explicit grasp / regrasp, and their perception.

Every primitive begins by grasping (approach with eq. (1) at a constant speed, close the grippers) and
ends by releasing, except pulling, which keeps holding so that the next decision sees whether the glove
is caught (the caught test reads the end-effector force). Controllers:

* pulling: linear constant-velocity waypoints of both grasps to the wrist, tracked with eq. (1);
* angle alignment: the left arm holds the wrist opening still; the right arm runs eq. (2) in the hand
  frame (x, y -> 0, z force -> f_z,d);
* base-to-tip: both arms run eq. (4) antagonistically (F_d = [0, 0, +4] N right, [0, 0, -4] N left)
  along the image-space plan deprojected to the hand plane (PBVS); ``vision_only`` sets K2 = 0.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import PerceptionError, PlanningError
from dressbot.core.rng import substream
from dressbot.garments.glove import N_FINGERS, FingerManipulation, GloveHand, GloveModel
from dressbot.garments.tube import BodyCapsule
from dressbot.perception.glove_features import (
    PinholeView,
    across_direction,
    angle_between_components,
    hand_mask,
    opening_segment,
    project_capsule,
    segment_components,
)
from dressbot.planning.image_planner import ImagePlannerConfig, plan_opening_path
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.decision import Conditions, Observation, tree_components
from dressbot.tasks.glove.robot import ARMS, KinematicDualArm
from dressbot.tasks.glove.scene import SEAM_GAP_M, SEAM_HEIGHT_M, SEAM_RADIUS_M

log = logging.getLogger(__name__)
F64 = NDArray[np.float64]
NAMES = ("wrist", "thumb", "index", "middle", "ring", "little")
FEATURE_NOISE_M = 0.002  # PBVS feature position noise (depth camera at ~0.6 m) [m]
DECISION_FORCE_SAMPLES = 10  # decisions average this many force estimates (0.2 s at 50 Hz)

OPENING_CLEARANCE_M = 0.005  # opening object half-width beyond the glove finger radius [m]
PRE_GOAL_M = 0.015  # the planned path ends this far beyond the target fingertip, on its axis [m]


@dataclass
class TrialLog:
    """Time series and events of one trial."""

    t_s: list[float] = field(default_factory=list)
    force_left_n: list[float] = field(default_factory=list)
    force_right_n: list[float] = field(default_factory=list)
    visual_error_m: list[float] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    #: the primitives selected so far (kept when a safety stop ends the trial mid-primitive)
    sequence: list[dict[str, Any]] = field(default_factory=list)
    frames: list[tuple[str, Any]] = field(default_factory=list)
    peak_true_n: dict[str, float] = field(default_factory=lambda: {"left": 0.0, "right": 0.0})
    peak_hand_contact_n: float = 0.0


class SafetyLimit(Exception):
    """Raised inside a primitive when an end-effector force exceeds the safety limit."""


class GloveWorld:
    """One trial's world: the glove model, the two arms, the camera and the clock.

    Args:
        hand: the hand.
        model: the glove (state updated in place).
        config: task configuration.
        seed: trial seed (noise streams are named substreams of it).
        render: build the renderer (needed for image perception and contact sheets).
        record_frames: keep one rendered frame per primitive.
    """

    def __init__(self, hand: GloveHand, model: GloveModel, config: GloveTaskConfig, seed: int,
                 render: bool = False, record_frames: bool = False) -> None:
        from dressbot.tasks.glove.scene import camera_view

        self.hand, self.model, self.cfg, self.seed = hand, model, config, seed
        self.view: PinholeView = camera_view(config.image_width, config.image_height)
        self.dt = 1.0 / config.control.rate_hz
        self.t = 0.0
        self.rng_feature = substream(seed, "glove.feature_noise")
        self.rng_fabric = substream(seed, "glove.fabric")
        R = hand.R
        park = {"left": hand.root.base_array + 0.15 * R[:, 0] + 0.1 * R[:, 1] + 0.2 * R[:, 2],
                "right": hand.root.base_array - 0.15 * R[:, 0] + 0.1 * R[:, 1] + 0.2 * R[:, 2]}
        #: where the grippers start and go after releasing: out of the camera's view of the glove
        self.park = park
        self.log = TrialLog()
        self.renderer: Any = None
        self.record_frames = record_frames
        rendering = render or record_frames or config.perception == "image"
        w, h = int(config.image_width * config.render_scale), int(config.image_height * config.render_scale)
        self.render_view: PinholeView = camera_view(w, h)
        self.robot: Any
        if config.robot_backend == "sim":
            from dressbot.tasks.glove.hand import shared_hand
            from dressbot.tasks.glove.scene import SimGloveRenderer, proxies_xml
            from dressbot.tasks.glove.sim_robot import CAMERA_NAME, SimDualArm

            hand_xml = shared_hand(hand.root.base_array, hand.R).mjcf(collisions=False)
            self.robot = SimDualArm(park, config.robot, seed, hand_xml, proxies_xml(),
                                    self.render_view if rendering else None)
            if rendering:
                self.renderer = SimGloveRenderer(self.robot.world, CAMERA_NAME)
        else:
            self.robot = KinematicDualArm(park, config.robot, substream(seed, "glove.robot"))
            if rendering:
                self.renderer = _renderer_for(hand, self.render_view)
        self._mask: NDArray[np.bool_] | None = None
        self._last_skeleton: dict[str, F64] | None = None
        self.mode = "free"
        self.finger: FingerManipulation | None = None
        #: optional episode recorder (``tasks.glove.episode.GloveEpisode``): step(world) after every tick
        self.recorder: Any = None

    # ------------------------------------------------------------ bookkeeping
    def tick(self, visual_error_m: float = float("nan")) -> None:
        self.robot.advance(self.dt)
        self.t += self.dt
        fl = float(np.linalg.norm(self.robot.true_applied_force("left")))
        fr = float(np.linalg.norm(self.robot.true_applied_force("right")))
        self.log.t_s.append(self.t)
        self.log.force_left_n.append(fl)
        self.log.force_right_n.append(fr)
        self.log.visual_error_m.append(visual_error_m)
        for a, f in (("left", fl), ("right", fr)):
            self.log.peak_true_n[a] = max(self.log.peak_true_n[a], f)
        if self.recorder is not None:
            self.recorder.step(self)
        if not self.robot.monitors_force and max(fl, fr) > self.cfg.robot.safety_force_n:
            raise SafetyLimit(f"end-effector force {max(fl, fr):.1f} N > {self.cfg.robot.safety_force_n} N")

    def event(self, name: str, detail: str) -> None:
        self.log.events.append((round(self.t, 3), name, detail))
        if self.recorder is not None:
            self.recorder.event(self.t, name, detail)
        log.debug("t=%.2f %s: %s", self.t, name, detail)

    def ee_force_n(self, samples: int = 1) -> float:
        """Largest estimated end-effector force magnitude over both arms [N] (the caught test's input),
        averaged over ``samples`` estimates (decisions read 0.2 s of samples while the arms hold still)."""
        return max(float(np.linalg.norm(np.mean([self.robot.estimated_force(a) for _ in range(samples)], axis=0)))
                   for a in ARMS)

    def snapshot(self, label: str) -> None:
        if self.record_frames and self.renderer is not None:
            self.renderer.update(self.model, {a: self.robot.tip_position(a) for a in ARMS})
            rgb, _ = self.renderer.render()
            self.log.frames.append((label, rgb))

    # ------------------------------------------------------------ perception
    def skeleton(self) -> dict[str, F64]:
        """Perceived glove skeleton (ground truth, or colour segmentation of a rendered RGB-D frame)."""
        truth = self.model.skeleton()
        if self.cfg.perception == "ground_truth":
            return truth
        self.renderer.update(self.model, {a: self.robot.tip_position(a) for a in ARMS})
        rgb, depth = self.renderer.render()
        radii = {"wrist": SEAM_RADIUS_M}
        for i, n in enumerate(NAMES[1:]):
            radii[n] = self.model.finger_tubes[i].rest_radius_m
        try:
            est = segment_components(rgb, depth, self.render_view, radii, self.hand.root.base_array,
                                     near=(self.hand.root, *self.hand.fingers))
        except PerceptionError:
            # the wrist seam is hidden (on the sim backend: under Baxter's wrist and gripper); a tracker
            # keeps the last perceived skeleton; with none yet, perception has failed
            if self._last_skeleton is None:
                raise
            last = self._last_skeleton
            grip = self._held_opening()
            # while the grippers hold the opening, the glove moved with them since the last frame
            shift = np.zeros(3) if grip is None else grip - last["c_1_1"]
            self.event("occluded", "wrist seam not visible: last skeleton moved with the grasp")
            return {k: v + shift for k, v in last.items()}
        out = {}
        for k, n in enumerate(NAMES):
            if n in est:
                out[f"c_{k + 1}_1"], out[f"c_{k + 1}_2"] = est[n].c1, est[n].c2
            else:  # occluded: keep the last known (here: the true) value, as a tracker would
                out[f"c_{k + 1}_1"], out[f"c_{k + 1}_2"] = truth[f"c_{k + 1}_1"], truth[f"c_{k + 1}_2"]
        if "wrist" in est:
            # the seam runs along the back of the palm: back to the opening's centre line (known hand pose)
            e = est["wrist"]
            dorsal = self.hand.R[:, 1]
            u = (e.c2 - e.c1) / max(float(np.linalg.norm(e.c2 - e.c1)), 1e-9)
            out["c_1_1"] = e.c1 - SEAM_HEIGHT_M * dorsal
            out["c_1_2"] = e.c2 + SEAM_GAP_M * u - SEAM_HEIGHT_M * dorsal
        grip = self._held_opening()
        if grip is not None and self._hidden(grip + SEAM_HEIGHT_M * self.hand.R[:, 1], depth):
            # the grippers hide the opening they hold: proprioception places it
            out["c_1_1"] = grip
        self._last_skeleton = dict(out)
        return out

    def _hidden(self, p_world: F64, depth: NDArray[np.float32], margin_m: float = 0.02,
                radius_m: float = 0.02) -> bool:
        """True if something is more than ``margin_m`` in front of ``p_world`` anywhere within ``radius_m``
        of it in the depth image (the seam's end is then partly hidden and its estimate biased)."""
        view = self.render_view
        uv = view.project(p_world)[0]
        r = max(1, int(round(radius_m * view.pixels_per_m(p_world))))
        u, v = int(round(uv[0])), int(round(uv[1]))
        if not (0 <= u < depth.shape[1] and 0 <= v < depth.shape[0]):
            return True
        z = float((view.T_world_camera[:3, :3].T @ (p_world - view.T_world_camera[:3, 3]))[2])
        win = depth[max(0, v - r):v + r + 1, max(0, u - r):u + r + 1]
        return bool(np.any((win > 0.0) & (win < z - margin_m)))

    def _held_opening(self) -> F64 | None:
        """Centre of the wrist opening while both grippers hold it (pulling), else None [m]."""
        if self.mode == "pull" and all(self.robot.closed[a] for a in ARMS):
            return 0.5 * (self.robot.tip_position("left") + self.robot.tip_position("right"))
        return None

    def body_targets(self) -> tuple[list[F64], list[F64]]:
        h = self.hand
        return [h.root.base_array] + [f.base_array for f in h.fingers], [h.root.tip_array] + [
            f.tip_array for f in h.fingers]

    def observe(self) -> tuple[Observation, dict[str, F64]]:
        """The tree T with its conditions from perception, and the skeleton used."""
        sk = self.skeleton()
        b1, b2 = self.body_targets()
        comps = tree_components(sk, b1, b2, NAMES)
        stadia = [project_capsule(self.view, _extended_past_base(c)) for c in (self.hand.root, *self.hand.fingers)]
        conds: dict[str, Conditions] = {}
        for comp in comps:
            k = comp.index
            radius = self.model.cuff.rest_radius_m if k == 0 else self.model.finger_tubes[k - 1].rest_radius_m
            a, b = opening_segment(self.view, comp.c1, radius, across_direction(stadia[k]))
            around = _crosses(a, b, stadia[k].p0, stadia[k].p1)
            misplaced = False
            if k > 0 and not around:
                misplaced = any(_crosses(a, b, stadia[j].p0, stadia[j].p1) for j in range(1, 6) if j != k)
            angle = angle_between_components(comp.c1, comp.c2, comp.b1, comp.b2)
            conds[comp.name] = Conditions(around, misplaced, angle)
        return Observation(comps, conds, self.ee_force_n(DECISION_FORCE_SAMPLES)), sk

    def obstacle_mask(self) -> NDArray[np.bool_]:
        if self._mask is None:
            self._mask = hand_mask(self.view, self.hand.fingers, self.cfg.planner.margin_px)
        return self._mask

    # ------------------------------------------------------------ motion helpers
    def release(self) -> None:
        """Open both grippers and move them back to their park poses (out of the camera's view of the
        glove, so that the next observation sees it; a gripper left over the palm hides the wrist seam and
        the decision would be taken on a stale skeleton)."""
        holding = any(self.robot.closed[a] for a in ARMS)
        for a in ARMS:
            self.robot.set_garment_force(a, np.zeros(3))
            self.robot.closed[a] = False
        self.mode = "free"
        self.finger = None
        if holding:
            self.t += self.cfg.control.grasp_time_s
            self.move_free(self.park)

    def approach(self, targets: dict[str, F64], timeout_s: float = 8.0) -> None:
        """Free-space move of the given arms to their grasp points with eq. (1), then close."""
        self.move_free(targets, timeout_s)
        for a in targets:
            self.robot.close_at(a, targets[a])  # the gripper closes on the fabric
        self.t += self.cfg.control.grasp_time_s

    def move_free(self, targets: dict[str, F64], timeout_s: float = 8.0) -> None:
        """Move the given arms (not holding the glove) to ``targets`` [m] with eq. (1) at the approach speed."""
        c = self.cfg.control
        start = {a: self.robot.tip_position(a) for a in targets}
        dist = max(float(np.linalg.norm(targets[a] - start[a])) for a in targets)
        T = dist / c.approach_speed_m_s
        t0 = self.t
        while True:
            tau = min(1.0, (self.t - t0) / max(T, 1e-6))
            done = True
            for a, goal in targets.items():
                p_d = start[a] + tau * (goal - start[a])
                p = self.robot.tip_position(a)
                # seed 000, eq. (1): qd = J^+ K ([P_d, R_d] - [P, R]) (orientation held: R_d = R)
                self.robot.command_velocity(a, c.k_position_per_s * 4.0 * (p_d - p), self.dt, c.approach_speed_m_s * 2)
                done &= bool(tau >= 1.0 and np.linalg.norm(goal - p) < 0.004)
            self.tick()
            if done or self.t - t0 > timeout_s:
                break

    def close(self) -> None:
        """Release the robot backend's resources (the sim world's GL context)."""
        self.robot.close()

    def wrist_grasp_points(self, c11: F64) -> dict[str, F64]:
        x = self.hand.R[:, 0]
        r = self.model.cuff.rest_radius_m
        return {"left": c11 + r * x, "right": c11 - r * x}

    def hand_local(self, v_world: F64) -> F64:
        return self.hand.R.T @ v_world

    def hand_world(self, v_local: F64) -> F64:
        return self.hand.R @ v_local


#: the body continues past a component's base (finger -> palm, hand -> forearm): an opening at or just
#: past the base is still around the component [m]
BASE_EXTENSION_M = 0.025


def _extended_past_base(cap: BodyCapsule) -> BodyCapsule:
    b = cap.base_array + BASE_EXTENSION_M * cap.axis
    return BodyCapsule(cap.name, (float(b[0]), float(b[1]), float(b[2])), cap.tip, cap.radius_m)


_RENDERERS: dict[tuple[Any, ...], Any] = {}


def _renderer_for(hand: GloveHand, view: PinholeView) -> Any:
    """One renderer per process and scene (building the GL context costs ~0.3 s; trials reuse it)."""
    from dressbot.tasks.glove.scene import GloveRenderer

    key = (hand, view.width, view.height, view.T_world_camera.tobytes())
    if key not in _RENDERERS:
        _RENDERERS[key] = GloveRenderer(hand, view)
    return _RENDERERS[key]


def _crosses(a: F64, b: F64, p: F64, q: F64) -> bool:
    """Whether 2-D segments a-b and p-q intersect."""

    def orient(o: F64, u: F64, w: F64) -> float:
        return float((u[0] - o[0]) * (w[1] - o[1]) - (u[1] - o[1]) * (w[0] - o[0]))

    d1, d2, d3, d4 = orient(p, q, a), orient(p, q, b), orient(a, b, p), orient(a, b, q)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0)


# ---------------------------------------------------------------- primitives
@dataclass
class PrimitiveOutcome:
    """What a primitive did (for logs and the trial record)."""

    primitive: str
    component: str
    ok: bool
    reason: str
    duration_s: float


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
        world.approach(world.wrist_grasp_points(c11_perceived))
        world.mode = "pull"
    start = {a: world.robot.tip_position(a) for a in ARMS}
    goal = world.wrist_grasp_points(world.hand.root.base_array)
    dist = max(float(np.linalg.norm(goal[a] - start[a])) for a in ARMS)
    T = dist / c.pull_speed_m_s
    t_start = world.t
    k = 0
    recent: list[float] = []
    while True:
        tau = min(1.0, (world.t - t_start) / max(T, 1e-6))
        _move_held_opening(world, {a: start[a] + tau * (goal[a] - start[a]) for a in ARMS})
        k += 1
        if tau >= 1.0 and all(np.linalg.norm(goal[a] - world.robot.tip_position(a)) < 0.004 for a in ARMS):
            return PrimitiveOutcome("pulling", "wrist", True, "reached the wrist", world.t - t0)
        recent.append(world.ee_force_n())
        if (stop_when_caught and len(recent) >= DECISION_FORCE_SAMPLES
                and float(np.mean(recent[-DECISION_FORCE_SAMPLES:])) > cfg.conditions.caught_force_n):
            return PrimitiveOutcome("pulling", "wrist", False, "caught (force > threshold)", world.t - t0)
        if (backtrack_check is not None and k % max(1, int(c.rate_hz / cfg.baseline2_check_hz)) == 0
                and backtrack_check(world)):
            return PrimitiveOutcome("pulling", "wrist", False, "pulling criteria failed", world.t - t0)
        if world.t - t_start > T + c.primitive_timeout_s:
            return PrimitiveOutcome("pulling", "wrist", False, "timeout", world.t - t0)


def _move_held_opening(world: GloveWorld, p_desired: dict[str, F64]) -> None:
    """One control step of both arms holding the wrist opening towards ``p_desired`` [m]: eq. (1), the
    pulling mechanics, the garment's forces back to the grippers."""
    c = world.cfg.control
    for a in ARMS:
        # seed 000, eq. (1): V = K ([P_d, R_d] - [P, R]), qd = J^+ V
        world.robot.command_velocity(a, c.k_position_per_s * (p_desired[a] - world.robot.tip_position(a)), world.dt,
                                     c.max_speed_m_s)
    step = world.model.pull(np.stack([world.robot.tip_position("left"), world.robot.tip_position("right")]))
    for idx, a in enumerate(ARMS):
        world.robot.set_garment_force(a, step.force_on_grippers_n[idx])
    world.tick()


def backtrack(world: GloveWorld, distance_m: float) -> None:
    """Move both grasps back (towards the fingertips) by ``distance_m`` with eq. (1), then let the fabric
    settle (free glove fingers take a new random lateral offset)."""
    c = world.cfg.control
    axis = world.hand.root.axis
    start = {a: world.robot.tip_position(a) for a in ARMS}
    T = distance_m / c.pull_speed_m_s
    t0 = world.t
    while world.t - t0 < T + 1.0:
        tau = min(1.0, (world.t - t0) / T)
        _move_held_opening(world, {a: start[a] - tau * distance_m * axis for a in ARMS})
    from dressbot.tasks.glove.scenario import FREE_OFFSET_SIGMA_M

    world.model.backtrack_relax(world.rng_fabric, FREE_OFFSET_SIGMA_M)


def angle_alignment(world: GloveWorld, c11: F64, c12: F64) -> PrimitiveOutcome:
    """Left holds the wrist opening; right grasps the finger area opposite it and runs eq. (2)."""
    c = world.cfg.control
    t0 = world.t
    m = world.model
    if world.mode != "pull":
        world.release()
        world.approach({"left": world.wrist_grasp_points(c11)["left"]})
    else:
        world.robot.closed["right"] = False
        world.robot.set_garment_force("right", np.zeros(3))
    world.mode = "angle"
    world.approach({"right": c12})
    axis = world.hand.root.axis
    wrist = world.hand.root.base_array
    left_hold = world.robot.tip_position("left")
    settled = 0.0
    while world.t - t0 < c.primitive_timeout_s:
        p = world.robot.tip_position("right")
        p_local = world.hand_local(p - wrist)
        f_local = world.hand_local(world.robot.estimated_force("right"))
        # seed 000, eq. (2): V_local = K [p_x,d - p_x, p_y,d - p_y, f_z,d - f_z] with p_x,d = p_y,d = 0
        v_local = np.array([c.k_angle_position_per_s * (0.0 - p_local[0]),
                            c.k_angle_position_per_s * (0.0 - p_local[1]),
                            c.k_angle_force_m_per_ns * (c.angle_force_n - f_local[2])])
        world.robot.command_velocity("right", world.hand_world(v_local), world.dt, c.max_speed_m_s)
        # eq. (1) holds the left grasp still
        world.robot.command_velocity("left", c.k_position_per_s * (left_hold - world.robot.tip_position("left")),
                                     world.dt, c.max_speed_m_s)
        # mechanics: the grasped far end sets the fold; the palm stretches along the axis
        p = world.robot.tip_position("right")
        lateral = (p - wrist) - float((p - wrist) @ axis) * axis
        m.set_fold(lateral)
        s_grip = world.hand.root_coordinate(p)
        stretch = (m.state.root_depth_m - s_grip) - float(m.palm_length_m[2])
        tension = m.params.palm_axial_stiffness_n_per_m * max(0.0, stretch)
        world.robot.set_garment_force("right", tension * axis)
        world.robot.set_garment_force("left", -tension * axis)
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
    view, hand = world.view, world.hand
    target = hand.fingers[finger]
    st = project_capsule(view, target)
    across = across_direction(st)
    mask = world.obstacle_mask()
    px_per_m = view.pixels_per_m(target.tip_array)
    radius = world.model.finger_tubes[finger].rest_radius_m + OPENING_CLEARANCE_M
    offset = across * radius * px_per_m
    # plan to a point just beyond the fingertip on its axis; the last leg pushes the opening onto the tip
    pre_goal = target.tip_array - PRE_GOAL_M * target.axis
    goal = view.project(pre_goal)[0]
    tip_px = view.project(target.tip_array)[0]
    start = view.project(c1)[0]
    prefix: list[F64] = []
    from dressbot.planning.image_planner import OpeningObject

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
    K, T = world.view.K, world.view.T_world_camera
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


def base_to_tip(world: GloveWorld, finger: int, c11: F64, c_i1: F64, c_i2: F64,
                plan: PlannedPath, vision_only: bool = False) -> PrimitiveOutcome:
    """Grasp the glove base (left) and the glove fingertip (right); drive the opening along the plan with
    the bi-manual hybrid force-vision controller, eq. (4) (``vision_only``: K2 = 0)."""
    c = world.cfg.control
    t0 = world.t
    m = world.model
    world.release()
    world.approach({"left": world.wrist_grasp_points(c11)["left"], "right": c_i2})
    slack = float(world.rng_fabric.uniform(1.0, 1.15))
    world.finger = FingerManipulation(m, finger, world.robot.tip_position("left"),
                                      world.robot.tip_position("right"), slack)
    world.mode = "finger"
    wps = plan.waypoints_world
    idx = 1 if len(wps) > 1 else 0
    f_d = {"right": np.array([0.0, 0.0, c.tension_force_n]), "left": np.array([0.0, 0.0, -c.tension_force_n])}
    k2 = 0.0 if vision_only else c.k_force_m_per_ns
    target = m.hand.fingers[finger]
    while world.t - t0 < c.primitive_timeout_s:
        xi_true = world.finger.xi
        xi = xi_true + world.rng_feature.normal(0.0, FEATURE_NOISE_M, size=3)
        while idx < len(wps) - 1 and np.linalg.norm(wps[idx] - xi) < c.waypoint_tol_m:
            idx += 1
        goal = wps[idx]
        if idx == len(wps) - 1:  # at the last waypoint push the opening onto the tip, along the finger
            goal = target.tip_array + 0.01 * target.axis
        e_local = world.hand_local(goal - xi)
        for a in ARMS:
            f_local = world.hand_local(world.robot.estimated_force(a))
            # seed 000, eq. (4): V_local = K1 (P_xi,d - P_xi) + K2 (F_d - F); eq. (3): qd = J^+ V_global
            v_local = c.k_vision_per_s * e_local + k2 * (f_d[a] - f_local)
            world.robot.command_velocity(a, world.hand_world(v_local), world.dt, c.max_speed_m_s)
        step = world.finger.update(world.robot.tip_position("left"), world.robot.tip_position("right"))
        world.robot.set_garment_force("left", step.force_on_grippers_n[0])
        world.robot.set_garment_force("right", step.force_on_grippers_n[1])
        world.log.peak_hand_contact_n = max(world.log.peak_hand_contact_n, step.hand_contact_n)
        world.tick(float(np.linalg.norm(wps[-1] - xi_true)))
        if step.entered is not None:
            if step.entered == finger:
                m.state.contains[finger] = ()
                changed = m.place_finger(finger, finger, push_dir=target.tip_array - c_i1)
                world.release()
                return PrimitiveOutcome("base_to_tip", NAMES[finger + 1], True,
                                        f"opening around its fingertip (topology changed: {changed})", world.t - t0)
            world.release()
            return PrimitiveOutcome("base_to_tip", NAMES[finger + 1], False,
                                    f"opening went over the wrong finger ({NAMES[step.entered + 1]})", world.t - t0)
    world.release()
    return PrimitiveOutcome("base_to_tip", NAMES[finger + 1], False, "timeout", world.t - t0)


def success(world: GloveWorld) -> tuple[bool, dict[str, float]]:
    """Every skeleton point within ``success_tol_m`` of its target (openings at their bases, the palm's far
    end at the knuckle line)."""
    m = world.model
    errs = m.alignment_errors_m()
    target_c12 = m.root_point(m.hand.root.length_m - float(m.palm_length_m[2]))
    errs["c_1_2"] = float(np.linalg.norm(m.palm_tip() - target_c12))
    ok = all(v <= world.cfg.success_tol_m for v in errs.values()) and all(
        m.state.contains[i] == (i,) for i in range(N_FINGERS))
    return ok, errs


def finger_on(model: GloveModel, i: int) -> int | None:
    c = model.state.contains[i]
    return c[0] if c else None



"""One glove trial's world as the primitives see it: two glove grasps on a :class:`~dressbot.sim.interfaces.Robot`.

:class:`GloveWorld` composes the parts of a trial — the robot and the world's glove
(:mod:`~dressbot.tasks.glove.backend`), the record (:mod:`~dressbot.tasks.glove.trial_log`), contact-sheet
frames (:mod:`~dressbot.tasks.glove.frames`), perception (:mod:`~dressbot.tasks.glove.perception`) and the
counted ground truth (:mod:`~dressbot.tasks.glove.oracle`) — and offers the motions every primitive is
made of, over the robot protocol only:

* :meth:`GloveWorld.command_position` — seed 000 eq. (1) through
  :class:`~dressbot.control.ResolvedRateController` (orientation held);
* :meth:`GloveWorld.command_joints` — a joint velocity from one of the hybrid controllers (eqs. (2)-(4));
* :meth:`GloveWorld.tick` — arms not commanded this period hold (a zero command through the safety
  monitor), then one control period (``robot.step()``), then the log;
* :meth:`GloveWorld.grasp` / :meth:`GloveWorld.release` — approach, close, wait the gripper's closing time;
  open, wait, retreat to the park poses.

The garment changes only through these motions: the world advances the glove after every step.
"""

from __future__ import annotations

import logging
from collections import deque
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.control import ResolvedRateController, applied_force_world
from dressbot.core.geometry import vector_norm
from dressbot.core.rng import substream
from dressbot.garments.glove import GloveHand, GloveModel
from dressbot.sim.interfaces import Arm, GraspStatus
from dressbot.tasks.glove.backend import ARMS, BAXTER_ARM, build_rig
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.decision import Observation
from dressbot.tasks.glove.frames import FrameRecorder
from dressbot.tasks.glove.oracle import GloveOracle
from dressbot.tasks.glove.perception import GlovePerception
from dressbot.tasks.glove.trial_log import TrialLog

log = logging.getLogger(__name__)
F64 = NDArray[np.float64]
#: decisions average the force estimates of this many control steps (0.2 s at 50 Hz)
DECISION_FORCE_SAMPLES = 10
#: a move has reached its target within this distance [m]
REACHED_M = 0.004
#: eq. (1) gain and speed cap of free-space moves, relative to the pulling gain and the approach speed
FREE_GAIN_FACTOR = 4.0
FREE_SPEED_FACTOR = 2.0
#: Baxter's open jaws reach this far from the grasp point along the jaw axis, which the start orientation
#: puts along the hand (robots/baxter.py: 40 mm travel + 6 mm offset + 5 mm half-thickness) [m]
JAW_REACH_ALONG_M = 0.051
#: closed, they reach 11 mm (6 mm offset + 5 mm half-thickness) [m]
CLOSED_JAW_REACH_ALONG_M = 0.011
#: a jaw's half-width across the jaw axis (robots/baxter.py) [m]
JAW_HALF_WIDTH_M = 0.008
#: a wrist grasp point lies this far beside the hand: a jaw's half-width across the jaw axis (8 mm,
#: robots/baxter.py) and 2 mm of clearance (our choice, issue 12) [m]
GRASP_STANDOFF_M = 0.010
#: grasps approach from this far above their grasp point (the hand's dorsal direction), then descend
#: straight down onto it, so the jaws come down beside the hand, not across it (seed 000 Fig. 3; our
#: choice of height: the hand's thickness, ~30 mm, and a margin) [m]
APPROACH_HEIGHT_M = 0.06
#: a closed gripper over the hand lower than this above the hand's plane is lifted before it opens
#: (the palm's back lies 15 mm above the plane; the palm-end grasp at 20 mm opens as before) [m]
OPEN_ABOVE_M = 0.018
#: a gripper approaching from the side starts this far beyond its target (:meth:`GloveWorld.grasp`): the
#: thumb's radius plus the open jaws' clearance, as APPROACH_HEIGHT_M is from above (our choice) [m]
SIDE_APPROACH_M = 0.06


def park_points(hand: GloveHand) -> dict[str, F64]:
    """Where the grippers start and go after releasing [m]: out of the camera's view of the glove."""
    R = hand.R
    return {"left": hand.root.base_array + 0.15 * R[:, 0] + 0.1 * R[:, 1] + 0.2 * R[:, 2],
            "right": hand.root.base_array - 0.15 * R[:, 0] + 0.1 * R[:, 1] + 0.2 * R[:, 2]}


class GloveWorld:
    """One trial's robot, glove, camera, perception, log and clock.

    Args:
        hand: the hand.
        model: the glove (from now on changed only by the world, from the grippers' motions).
        config: task configuration.
        seed: trial seed (noise streams are named substreams of it).
        render: give the trial a camera even with ground-truth perception.
        record_frames: keep one rendered frame per primitive.
    """

    def __init__(self, hand: GloveHand, model: GloveModel, config: GloveTaskConfig, seed: int,
                 render: bool = False, record_frames: bool = False) -> None:
        from dressbot.tasks.glove.scene import camera_view

        self.hand, self.cfg, self.seed = hand, config, seed
        c = config.control
        self.dt = 1.0 / c.rate_hz
        self.rng_feature = substream(seed, "glove.feature_noise")
        #: where the grippers start and go after releasing: out of the camera's view of the glove
        self.park = park_points(hand)
        rendering = render or record_frames or config.perception == "image"
        w, h = int(config.image_width * config.render_scale), int(config.image_height * config.render_scale)
        self.rig = build_rig(hand, model, config, seed, self.park, camera_view(w, h) if rendering else None)
        self.robot = self.rig.robot
        self.oracle = GloveOracle(self.rig.coupling)
        self.log = TrialLog()
        self.frames = FrameRecorder(self.rig.camera if record_frames else None, self.log)
        self.perception = GlovePerception(hand, config, self.rig.camera, self.oracle, self.event, lambda: self.t)
        self.arms: dict[str, Arm] = {a: self.robot.arm(BAXTER_ARM[a]) for a in ARMS}
        self.R_hold = {a: self.arms[a].tip_pose().R.copy() for a in ARMS}
        #: seed 000 eq. (1) for held moves (pulling, backtracking, holding) and for free-space moves
        self.eq1_held = ResolvedRateController(
            gain_per_s=(c.k_position_per_s,) * 3 + (c.k_orientation_per_s,) * 3, damping=c.pinv_damping,
            max_linear_speed_m_s=c.max_speed_m_s)
        self.eq1_free = ResolvedRateController(
            gain_per_s=(FREE_GAIN_FACTOR * c.k_position_per_s,) * 3 + (c.k_orientation_per_s,) * 3,
            damping=c.pinv_damping, max_linear_speed_m_s=FREE_SPEED_FACTOR * c.approach_speed_m_s)
        self._t0 = self.robot.now()
        self._commanded: set[str] = set()
        self._forces: dict[str, deque[F64]] = {a: deque(maxlen=DECISION_FORCE_SAMPLES) for a in ARMS}
        #: what the task is doing with the glove ("free", "pull", "angle", "finger"): its own intent
        self.mode = "free"
        #: largest robot-hand contact force so far (MuJoCo's contacts, simulator truth for the record) [N]
        #: and when [s]
        self.peak_robot_hand_contact_n = 0.0
        self.peak_robot_hand_contact_t_s = 0.0
        #: per arm, the points an open gripper passes on its way out before parking (:meth:`leave`)
        self._leave: dict[str, list[F64]] = {}
        #: optional episode recorder (``tasks.glove.episode.GloveEpisode``): step(world) after every tick
        self.recorder: Any = None

    # ------------------------------------------------------------ clock and bookkeeping
    @property
    def t(self) -> float:
        """Trial time [s] on the robot's clock."""
        return self.robot.now() - self._t0

    def tick(self, visual_error_m: float = float("nan")) -> None:
        """Hold the arms not commanded this period, wait one control period, log it."""
        for a in ARMS:
            if a not in self._commanded:
                arm = self.arms[a]
                arm.command_joint_velocities(np.zeros(len(arm.joint_names)))
        self._commanded.clear()
        self.robot.step()
        for a in ARMS:
            self._forces[a].append(self.applied_force(a))
        fl = vector_norm(self.rig.true_force(BAXTER_ARM["left"]))
        fr = vector_norm(self.rig.true_force(BAXTER_ARM["right"]))
        self.log.sample(self.t, fl, fr, visual_error_m)
        contact = max(self.rig.person_contact_force(BAXTER_ARM[a]) for a in ARMS)
        if contact > self.peak_robot_hand_contact_n:  # NaN (a real robot) never is
            self.peak_robot_hand_contact_n, self.peak_robot_hand_contact_t_s = contact, self.t
        if self.recorder is not None:
            self.recorder.step(self)

    def event(self, name: str, detail: str) -> None:
        self.log.events.append((round(self.t, 3), name, detail))
        if self.recorder is not None:
            self.recorder.event(self.t, name, detail)
        log.debug("t=%.2f %s: %s", self.t, name, detail)

    def snapshot(self, label: str) -> None:
        self.frames.snapshot(label)

    def close(self) -> None:
        """Release the robot backend's resources (the world's GL contexts)."""
        self.rig.close()

    # ------------------------------------------------------------ sensing (protocol only)
    def tip(self, a: str) -> F64:
        """Grasp-point position (3,) of glove grasp ``a`` [m], world frame."""
        return self.arms[a].tip_pose().p

    def applied_force(self, a: str) -> F64:
        """Force (3,) [N] glove grasp ``a`` applies to the glove, from the wrench estimate."""
        return applied_force_world(self.arms[a].estimated_wrench())

    def ee_force_n(self, samples: int = 1) -> float:
        """Largest estimated end-effector force magnitude over both grasps [N] (the caught test's input),
        averaged over the estimates of the last ``samples`` control steps (decisions read 0.2 s)."""
        out = 0.0
        for a in ARMS:
            hist = list(self._forces[a])[-samples:] or [self.applied_force(a)]
            out = max(out, float(np.linalg.norm(np.mean(hist, axis=0))))
        return out

    def closed(self, a: str) -> bool:
        """Whether glove grasp ``a``'s gripper is closed (proprioception, held or not)."""
        return self.arms[a].grasp_status() is not GraspStatus.OPEN

    def held_opening(self) -> F64 | None:
        """Centre of the wrist opening while both grippers hold it (pulling), else None [m]: the grasps'
        midpoint moved back along the hand by :meth:`held_opening_lag_m`."""
        if self.mode == "pull" and all(self.closed(a) for a in ARMS):
            mid = 0.5 * (self.tip("left") + self.tip("right"))
            return mid - self.held_opening_lag_m() * self.hand.root.axis
        return None

    def held_opening_lag_m(self) -> float:
        """How far the held wrist opening trails the two grasps along the hand, towards the fingertips [m]:
        the fabric between grasp and opening stretches until it pulls the opening against its friction,
        so the sensed pull along the hand (both grasps, the last :data:`DECISION_FORCE_SAMPLES` estimates)
        over the glove's catalogue stiffness (``GloveTaskConfig.nominal_glove_stiffness_n_per_m``). The
        grasps' midpoint alone put a pull that ended 17-20 mm short at the wrist, and Algorithm 1 called
        the glove complete (fifth session, dev seeds 1, 4, 11). 0 without a stiffness."""
        k = self.cfg.nominal_glove_stiffness_n_per_m
        if k <= 0.0:
            return 0.0
        axis = self.hand.root.axis  # fingertips -> wrist: the grasps pull the glove this way
        pull_n = sum(float(np.mean(list(self._forces[a]) or [self.applied_force(a)], axis=0) @ axis) for a in ARMS)
        return max(0.0, pull_n) / k

    def observe(self, settle: bool = True) -> tuple[Observation, dict[str, F64]]:
        """Perception's observation (tree, conditions, caught force) and the skeleton used.

        The caught test of a decision taken while both grasps still hold the wrist opening (after a
        pull) reads the pull's last :data:`DECISION_FORCE_SAMPLES` estimates, the reading the pull
        stopped on: seed 000 §III-B's caught state is the garment "caught while pulling due to
        friction", and Algorithm 1 decides on it. Read again after the arms stopped, the same held glove
        read 0.3 N below its true tension (the deadband's shrink), while the moving arms had read
        0.8-1.0 N above it (unmodelled joint friction), so a pull stopped as caught was seen as not caught
        and pulled again (docs/glove.md, "Caught"). Every other decision (nothing held) reads the
        estimates at rest.

        Args:
            settle: hold the arms still for :data:`DECISION_FORCE_SAMPLES` control steps first (decisions
                between primitives); False reads the estimates of the last steps as they are (checks
                during a motion, baseline 2).
        """
        force_n = self.ee_force_n(DECISION_FORCE_SAMPLES)
        held = self.held_opening() is not None
        if settle:
            self.hold(DECISION_FORCE_SAMPLES * self.dt)
            if not held:
                force_n = self.ee_force_n(DECISION_FORCE_SAMPLES)
        return self.perception.observe(force_n, self.held_opening())

    # ------------------------------------------------------------ commands
    def command_position(self, a: str, p_des_m: F64, free: bool = False) -> None:
        """Seed 000 eq. (1): drive grasp ``a`` towards ``p_des_m`` (3,) [m], start orientation held."""
        ctl = self.eq1_free if free else self.eq1_held
        self.command_joints(a, ctl.command(self.arms[a], p_des_m, self.R_hold[a]))

    def command_joints(self, a: str, qd_rad_s: F64) -> None:
        """Send a joint velocity command (n,) [rad/s] to grasp ``a``'s arm (through the safety monitor)."""
        self.arms[a].command_joint_velocities(qd_rad_s)
        self._commanded.add(a)

    def hold(self, duration_s: float) -> None:
        """Keep both arms still for ``duration_s`` [s] (a gripper closing or opening)."""
        for _ in range(max(1, int(round(duration_s / self.dt)))):
            self.tick()

    def move_free(self, targets: dict[str, F64], timeout_s: float = 8.0) -> None:
        """Move the given grasps to ``targets`` [m] with eq. (1), along straight lines at the approach speed."""
        c = self.cfg.control
        start = {a: self.tip(a) for a in targets}
        dist = max(vector_norm(targets[a] - start[a]) for a in targets)
        T = dist / c.approach_speed_m_s
        t0 = self.t
        while True:
            tau = min(1.0, (self.t - t0) / max(T, 1e-6))
            done = True
            for a, goal in targets.items():
                p = self.tip(a)
                self.command_position(a, start[a] + tau * (goal - start[a]), free=True)
                done &= bool(tau >= 1.0 and np.linalg.norm(goal - p) < REACHED_M)
            self.tick()
            if done or self.t - t0 > timeout_s:
                break

    def grasp(self, targets: dict[str, F64], timeout_s: float = 8.0,
              from_side: dict[str, F64] | None = None) -> bool:
        """Approach the given grasp points [m] (eq. (1)), close the grippers, wait the closing time.

        Returns whether every gripper holds fabric (``GraspStatus.HOLDING``); a miss is logged. The
        grippers first go to :data:`APPROACH_HEIGHT_M` above their targets, then descend onto them. A
        gripper in ``from_side`` (a unit direction (3,) in the hand's plane, pointing away from the hand)
        comes in from that side instead: to :data:`SIDE_APPROACH_M` beyond its target at
        :data:`APPROACH_HEIGHT_M` above the hand's plane, down to the target's height there, then in
        along the direction (a target below the hand, e.g. the glove thumb under the thumb, is not reached
        through the hand); it leaves the same way when it releases (:meth:`release`).
        """
        up = APPROACH_HEIGHT_M * self.hand.R[:, 1]
        first, second = {a: p + up for a, p in targets.items()}, dict(targets)
        for a in targets:
            self._leave.pop(a, None)
        for a, u in (from_side or {}).items():
            pre = targets[a] + SIDE_APPROACH_M * u
            high = self.above_hand(pre, APPROACH_HEIGHT_M)
            first[a], second[a] = high, pre
            self._leave[a] = [pre, high]
        self.move_free(first, timeout_s)
        self.move_free(second, timeout_s)
        if from_side:
            self.move_free(dict(targets), timeout_s)
        for a in targets:
            self.arms[a].close_gripper()
        self.hold(self.cfg.control.grasp_time_s)
        missed = [a for a in targets if self.arms[a].grasp_status() is not GraspStatus.HOLDING]
        if missed:
            self.event("grasp_missed", f"{', '.join(missed)} closed on nothing")
        return not missed

    def release(self) -> None:
        """Open both grippers and move them back to their park poses (out of the camera's view of the
        glove, so that the next observation sees it; a gripper left over the palm hides the wrist seam and
        the decision would be taken on a stale skeleton).

        A lift straight up along the hand's dorsal axis before parking (tried in this session's contact
        branch against dev seed 9's 26.6 N stop, where the open jaws were dragged through the wrist) drove
        Fig. 5's wrist gripper into the hand instead (131-196 N, quick Fig. 5 hybrid 8/10 -> 0/10) and did
        not change seed 9's outcome; it was taken out again (docs/glove.md).

        A closed gripper that eq. (4) has moved over the hand, lower than :data:`OPEN_ABOVE_M` (inside
        the hand's lateral section at its depth; the known hand), opens only after it has been lifted,
        still closed, to :data:`APPROACH_HEIGHT_M` above the hand's plane: its jaws open +-51 mm along the
        hand, and opened there they struck the fingers and the palm (fourth session: 13 of Fig. 4's 16
        trials, 16-51 N). The other gripper opens first, so the lifted one holds the cuff alone and the
        glove takes no force from the lift (``GloveCoupling``: one cuff grasp is no setting). So is
        base-to-tip's wrist gripper when its open jaws would reach into the hand (:meth:`_jaws_meet_hand`)."""
        holding = any(self.closed(a) for a in ARMS)
        # base-to-tip's wrist gripper ("left" on the cuff), moved sideways by eq. (4), may have come close
        # beside the hand; a pull's grasps stay at the hand's outline and the fingertip gripper above it
        cuff_moved = "left" if self.mode == "finger" else None
        low = [a for a in ARMS if self.closed(a)
               and (self._over_hand(self.tip(a)) or (a == cuff_moved and self._jaws_meet_hand(self.tip(a))))]
        for a in ARMS:
            if a not in low:
                self.arms[a].open_gripper()
        self.mode = "free"
        if low:
            self.hold(self.cfg.control.grasp_time_s)
            self.move_free({a: self.above_hand(self.tip(a), APPROACH_HEIGHT_M) for a in low})
            for a in low:
                self.arms[a].open_gripper()
        if holding:
            self.hold(self.cfg.control.grasp_time_s)
            self.leave(ARMS)

    def _over_hand(self, p_world_m: F64) -> bool:
        """Whether ``p_world_m`` (3,) [m] lies over the hand (within its lateral section at that root depth,
        between the wrist and the fingertips) lower than :data:`OPEN_ABOVE_M` above its plane."""
        h = self.hand
        local = h.R.T @ (p_world_m - h.root.base_array)
        if not (0.0 <= local[2] <= h.root.length_m) or local[1] >= OPEN_ABOVE_M:
            return False
        neg, pos = h.section_extents_m(h.root_coordinate(p_world_m))
        return bool(-neg <= local[0] <= pos)

    def _jaws_meet_hand(self, p_world_m: F64) -> bool:
        """Whether the jaws of a gripper at ``p_world_m`` (3,) [m], opened there (they reach
        :data:`JAW_REACH_ALONG_M` either way along the hand), would reach into the hand's section (its
        lateral reach at their depth plus :data:`JAW_HALF_WIDTH_M`) lower than :data:`OPEN_ABOVE_M` above
        its plane. Sixth session, dev seed 14: a wrist gripper that eq. (4) had moved to 7 mm beside the
        palm at the little finger's base opened its jaws into the little finger (6 N)."""
        h = self.hand
        z = h.R[:, 2]
        for q in (p_world_m + JAW_REACH_ALONG_M * z, p_world_m - JAW_REACH_ALONG_M * z):
            local = h.R.T @ (q - h.root.base_array)
            if local[1] >= OPEN_ABOVE_M:
                continue
            neg, pos = h.section_extents_m(h.root_coordinate(q))
            if -neg - JAW_HALF_WIDTH_M <= local[0] <= pos + JAW_HALF_WIDTH_M:
                return True
        return False

    def leave(self, arms: tuple[str, ...] | list[str]) -> None:
        """Move the given (open) grippers to their park poses; one that came in from the side
        (:meth:`grasp`) first goes back out the way it came, and one whose park lies across the hand (the
        wrist gripper on the cuff's far edge, sixth session) first rises to :data:`APPROACH_HEIGHT_M` above
        the hand's plane (straight across, it went through the palm: dev seed 14, 16.2 N)."""
        while any(self._leave.get(a) for a in arms):
            self.move_free({a: self._leave[a].pop(0) for a in arms if self._leave.get(a)})
        x, y = self.hand.R[:, 0], self.hand.R[:, 1]
        base = self.hand.root.base_array
        across = {a: self.above_hand(self.tip(a), APPROACH_HEIGHT_M) for a in arms
                  if float((self.tip(a) - base) @ y) < APPROACH_HEIGHT_M - REACHED_M
                  and float((self.tip(a) - base) @ x) * float((self.park[a] - base) @ x) < 0.0}
        if across:
            self.move_free(across)
        self.move_free({a: self.park[a] for a in arms})

    def open_gripper(self, a: str) -> None:
        """Open one gripper (no wait)."""
        self.arms[a].open_gripper()

    # ------------------------------------------------------------ frames and geometry
    def wrist_grasp_points(self, c11: F64, jaws_open: bool = True) -> dict[str, F64]:
        """The two grasp points on the wrist opening's lateral edges, the opening centred at ``c11`` [m].

        The opening follows the hand's flat section, so each edge lies beside the hand: the grasp point is
        the hand's reach on that side (``GloveHand.section_m``; the largest over the depths the jaws
        span, :data:`JAW_REACH_ALONG_M` either way along the hand when open (approach), else
        :data:`CLOSED_JAW_REACH_ALONG_M` (holding)) plus :data:`GRASP_STANDOFF_M`, measured from the hand's
        axis: sideways the points are set from the hand, not from the perceived centre, whose lateral error
        (~10 mm on seeds 2 and 5) put one jaw 6 mm into the index finger's side as it came down (16-21 N,
        the base-to-tip safety stops; contact branch). ``c11`` gives the depth and the height.
        """
        hand = self.hand
        x = hand.R[:, 0]
        c11 = c11 - float((c11 - hand.root.base_array) @ x) * x  # onto the hand's axis sideways
        s = hand.root_coordinate(c11)
        reach_along = JAW_REACH_ALONG_M if jaws_open else CLOSED_JAW_REACH_ALONG_M
        depths = s + np.linspace(-reach_along, reach_along, 21)
        reach = np.array([hand.section_extents_m(float(d)) for d in depths]).max(axis=0)
        return {"left": c11 + (reach[1] + GRASP_STANDOFF_M) * x, "right": c11 - (reach[0] + GRASP_STANDOFF_M) * x}

    def above_hand(self, p_world_m: F64, height_m: float) -> F64:
        """``p_world_m`` (3,) [m] moved along the hand's dorsal axis to ``height_m`` above the hand's
        plane (the root axis's; the open hand is flat): a grasp from above on the hand sets its height
        from the hand, not from a perceived point's height (perception errs in height too)."""
        y = self.hand.R[:, 1]
        return p_world_m + (height_m - float((p_world_m - self.hand.root.base_array) @ y)) * y

    def hand_local(self, v_world: F64) -> F64:
        return self.hand.R.T @ v_world

    def hand_world(self, v_local: F64) -> F64:
        return self.hand.R @ v_local

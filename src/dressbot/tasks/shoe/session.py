"""The assistant session: the decision module wired to perception, motion, speech and the user profile.

A session keeps a simulated clock (``clock_s``): robot phrases and motions advance it (a phrase and the
motion it announces run in parallel), the caller advances it for the user's own actions. Commands come
as semantic tags (voice, WAV or typed text: the session does not care), skeleton frames come from the
Kinect 2 tracker at 10 Hz.

Thread safety: :meth:`AssistantSession.request_abort` and :meth:`AssistantSession.request_stop` may be
called from any thread (e.g. the browser viewer's abort button); the request is queued and handled, as
the spoken "abort"/"stop", at the next :meth:`AssistantSession.poll` (the CLI loop and every session
call poll first), and a robot in motion sees :meth:`AssistantSession.interrupt_requested`.

Listening while moving (issue 15): every motion runs in control periods of the robot, and before each
period the session polls its :class:`~dressbot.tasks.shoe.dialogue.CommandSource` at the session time
(:meth:`AssistantSession.now_s`). A "stop" or "abort" heard by then halts the arm at once -- within one
control period of its recognition -- and skips the rest of the motion (the remaining directional
points, the gripper closing of a pick); it is then handled as a decision. Other commands heard during a
motion are handled after it. What the gripper holds after a pick, return or release is reported to the
decision module from the robot's grasp status, so the task state always matches the gripper.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import PerceptionError
from dressbot.hri.grammar import Command
from dressbot.hri.pointing import (
    PointingEstimate,
    closest_shoe,
    pointing_target,
)
from dressbot.hri.posture import PostureConfig, PostureRecognizer
from dressbot.hri.tts import Speaker
from dressbot.perception.skeleton_tracking import TrackedFrame
from dressbot.sim.interfaces import GraspStatus
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.dialogue import CommandSource, ConfirmationPolicy, HeardCommand, load_policy
from dressbot.tasks.shoe.fsm import IMMEDIATE_EVENTS, Action, Decision, DecisionModule, State
from dressbot.tasks.shoe.motion import ShoeMotion, approach_waypoints, delivery_position
from dressbot.tasks.shoe.personalization import (
    Adjustment,
    CalibrationRoutine,
    DeliveryOffset,
    ShoeProfile,
    default_profile,
    load_profile,
    save_profile,
)
from dressbot.usermodel.store import ProfileStore

log = logging.getLogger(__name__)

#: what a moving arm takes as "stop" besides "stop" and "abort": speech the recogniser rejected (None) and
#: "no". Measured (issue 15, benchmarks/bench_speech.py): one held-out voice's "stop" was heard as "no"
#: and rejected in 4 of 15 runs, which would have let the arm move on.
UNCLEAR_WHILE_MOVING: tuple[str | None, ...] = (None, "no")
F64 = NDArray[np.float64]

#: gripper must move when the followed target moves more than this [m] (chosen deadband)
FOLLOW_DEADBAND_M = 0.03
#: averaging window of the tracked knee and ankle for the delivery pose [s] (chosen)
FOLLOW_WINDOW_S = 0.5
#: shortest horizontal knee->ankle projection for which beta of eq. (5) is trusted [m] (chosen): with the
#: shank near vertical the direction is noise, and the robot holds its last target instead
MIN_SHANK_XY_M = 0.15


@dataclass
class SessionLog:
    """What happened, for metrics: (time [s], kind, detail) events and counters."""

    events: list[tuple[float, str, str]] = field(default_factory=list)
    wrong_picks: int = 0
    picks: int = 0
    rejected_inputs: int = 0
    inconsistent_inputs: int = 0
    #: read-backs asked, and how they ended
    confirmations_asked: int = 0
    confirmations_skipped: int = 0
    #: session time from a heard "stop"/"abort" to the arm's halt, per interrupt of a motion [s]
    stop_latencies_s: list[float] = field(default_factory=list)
    #: session time from the end of the spoken "stop"/"abort" to the arm's halt, when the command source
    #: knows when the speech ended (a continuous listener) [s]
    speech_to_halt_s: list[float] = field(default_factory=list)


class AssistantSession:
    """One user's session with the shoe assistant.

    Args:
        config: assistant parameters.
        robot: the motion layer over a robot-protocol WAM (default: the kinematic WAM,
            :class:`~dressbot.tasks.shoe.backends.KinematicShoeBackend`); its moves stop early on
            :meth:`interrupt_requested`.
        shoes: colour -> grasp point (3,) in the robot frame of the shoes on the platform; or a callable
            returning it (e.g. the HSV recogniser on a Kinect 1 frame), evaluated on every request.
        speaker: the robot's voice (default: silent).
        store: profile store (None: nothing is loaded or saved).
        user: user name for the profile.
        commands: commands heard while the session runs (polled between control periods of every
            motion, and at every session call); None: only the calls' own commands.
        policy: when a read-back may be skipped (default: the user's stored policy, else never).
    """

    def __init__(
        self,
        config: AssistConfig | None = None,
        robot: ShoeMotion | None = None,
        shoes: Mapping[str, F64] | Callable[[], Mapping[str, F64]] | None = None,
        speaker: Speaker | None = None,
        store: ProfileStore | None = None,
        user: str | None = None,
        commands: CommandSource | None = None,
        policy: ConfirmationPolicy | None = None,
    ) -> None:
        self.config = config or AssistConfig()
        if robot is None:
            from dressbot.tasks.shoe.backends import KinematicShoeBackend

            robot = KinematicShoeBackend(self.config).motion
        self.robot: ShoeMotion = robot
        if shoes is None:
            fixed = {c: np.array(p) for c, p in self.config.scene.shoe_positions().items()}
            self._shoes: Callable[[], Mapping[str, F64]] = lambda: fixed
        elif callable(shoes):
            self._shoes = shoes
        else:
            fixed2 = {c: np.asarray(p, dtype=float) for c, p in shoes.items()}
            self._shoes = lambda: fixed2
        self.speaker = speaker or Speaker(silent=True)
        self.store = store
        self.user = user
        self.profile: ShoeProfile = default_profile(self.config.delivery)
        self.profile_message: str | None = None
        if store is not None and user is not None:
            self.profile, self.profile_message = load_profile(store, user, self.config.delivery)
        if policy is None:
            policy = load_policy(store, user) if store is not None and user is not None else ConfirmationPolicy()
        self.policy = policy
        self.commands = commands
        self.fsm = DecisionModule(calibration_order=self.config.scene.colors, confirm=self.config.confirm_motion)
        self.posture = PostureRecognizer(PostureConfig(self.config.posture_threshold_m, self.config.skeleton_rate_hz))
        self.clock_s = 0.0
        self.log = SessionLog()
        self.frame: TrackedFrame | None = None
        self._recent: list[TrackedFrame] = []
        self._calibration: CalibrationRoutine | None = None
        self._adjust: Adjustment | None = None
        self._adjusted = False
        self._grasp_points: dict[str, F64] = {}
        self._requests: queue.SimpleQueue[str] = queue.SimpleQueue()
        self._interrupt = threading.Event()
        self._lock = threading.RLock()
        #: (session clock, robot clock) at the start of the running motion (None: not moving)
        self._motion_base: tuple[float, float] | None = None
        #: commands heard during a motion, handled after it; times of heard stops not yet halted
        self._deferred: list[HeardCommand] = []
        self._stop_heard_s: list[float] = []
        self._stop_spoken_s: list[float] = []
        self._polling = False
        self.robot.should_stop = self._should_stop  # a stop/abort request halts a move in progress

    # ------------------------------------------------------------------ thread-safe external requests
    def request_abort(self) -> None:
        """Ask for an abort from any thread (e.g. the viewer's button); handled at the next :meth:`poll`."""
        self._requests.put("abort")
        self._interrupt.set()

    def request_stop(self) -> None:
        """Ask for a stop from any thread; handled at the next :meth:`poll`."""
        self._requests.put("stop")
        self._interrupt.set()

    def interrupt_requested(self) -> bool:
        """True while a stop/abort request waits (robots in motion check this to halt)."""
        return self._interrupt.is_set()

    def now_s(self) -> float:
        """The session clock [s], including the part of a motion in progress."""
        base = self._motion_base
        if base is None:
            return self.clock_s
        return base[0] + (self.robot.robot.now() - base[1])

    def _should_stop(self) -> bool:
        """Polled once per control period while the robot moves: a heard or requested stop/abort."""
        if self.commands is not None:
            for hc in self.commands.poll(self.now_s()):
                tag = hc.command.tag if hc.command is not None else None
                if tag in IMMEDIATE_EVENTS or tag in UNCLEAR_WHILE_MOVING:
                    # an utterance the recogniser rejected, or a "no", while the arm moves is taken as a
                    # "stop": a stop misheard as something else must still halt the arm (issue 15)
                    event = tag if tag in IMMEDIATE_EVENTS else "stop"
                    self._note("heard_moving", tag if tag is not None else f"unclear: {hc.heard!r}")
                    self._stop_heard_s.append(hc.time_s)
                    if math.isfinite(hc.speech_end_s):
                        self._stop_spoken_s.append(hc.speech_end_s)
                    self._requests.put(event)
                    self._interrupt.set()
                else:
                    self._deferred.append(hc)
        stop = self._interrupt.is_set()
        if stop and self._stop_heard_s:
            # the caller halts the arm now (before the next control period)
            t = self.now_s()
            self.log.stop_latencies_s += [t - h for h in self._stop_heard_s]
            self.log.speech_to_halt_s += [t - h for h in self._stop_spoken_s]
            self._stop_heard_s, self._stop_spoken_s = [], []
        return stop

    def poll(self) -> list[Decision]:
        """Handle queued stop/abort requests, then commands heard by now; returns their decisions."""
        out: list[Decision] = []
        if self._polling:
            return out
        self._polling = True
        try:
            while True:
                try:
                    ev = self._requests.get_nowait()
                except queue.Empty:
                    heard = self._deferred + (self.commands.poll(self.now_s()) if self.commands is not None else [])
                    self._deferred = []
                    if not heard:
                        break
                    for hc in heard:
                        d = self._handle(hc.command, hc.heard, hc.confidence)
                        if d is not None:
                            out.append(d)
                    continue
                with self._lock:
                    if self._requests.empty():
                        self._interrupt.clear()
                    self._stop_heard_s, self._stop_spoken_s = [], []
                    self._note("request", ev)
                    out.append(self._dispatch(ev, None))
        finally:
            self._polling = False
        return out

    def greet(self) -> None:
        """First contact: the robot says what to say first ("say begin to start")."""
        with self._lock:
            self.clock_s += self._speak("greeting")

    @property
    def state(self) -> State:
        return self.fsm.state

    # ------------------------------------------------------------------ inputs
    def _note(self, kind: str, detail: str) -> None:
        self.log.events.append((round(self.clock_s, 3), kind, detail))

    def handle_command(self, command: Command | None, heard: str = "",
                       confidence: float | None = None) -> Decision | None:
        """A recognised command (None: a rejected or unknown utterance -> "please repeat").

        Args:
            command: the command, or None.
            heard: what was heard (for the log).
            confidence: the recogniser's confidence (0-1; None: unknown, e.g. typed); the user's
                :class:`~dressbot.tasks.shoe.dialogue.ConfirmationPolicy` may skip the read-back above a
                threshold.
        """
        self.poll()
        d = self._handle(command, heard, confidence)
        self.poll()  # stops heard during its motion, then what else was heard
        return d

    def _handle(self, command: Command | None, heard: str, confidence: float | None) -> Decision | None:
        with self._lock:
            if command is None:
                self.log.rejected_inputs += 1
                self._note("rejected", heard)
                self._speak("repeat")
                return None
            self._note("command", command.tag)
            color = None
            if command.tag == "take":
                est = self.pointed_shoe()
                color = est.shoe if est is not None else None
                if est is not None:
                    self._note("pointing", est.shoe)
            skip = self.policy.skips(confidence)
            d = self._dispatch(command.tag, color, confirmed=skip)
            if d.after is d.before and self.fsm.pending is not None and d.event == self.fsm.pending.event:
                self.log.confirmations_asked += 1
                self._note("confirm", self.fsm.pending.readback)
            elif skip and (any(a.kind in ("pick", "release", "start_adjust") for a in d.actions)
                           or (d.after is State.WAIT_POSTURE and d.before is not State.WAIT_POSTURE)):
                self.log.confirmations_skipped += 1
                self._note("confirm_skipped", f"{command.tag} {confidence:.3f}" if confidence is not None else "")
            return d

    def on_skeleton(self, frame: TrackedFrame | None) -> Decision | None:
        """A Kinect 2 frame (None: lost); updates posture (10 Hz) and the followed delivery pose."""
        self.poll()
        if frame is None:
            return None
        with self._lock:
            self.frame = frame
            self._recent.append(frame)
            self._recent = self._recent[-int(self.config.skeleton_rate_hz * 2):]
            ev = self.posture.update(frame.joint("HipRight"), frame.joint("KneeRight"), frame.joint("AnkleRight"))
            if ev is not None:
                self._note("posture", ev)
                return self._dispatch(ev, None)
            if self.fsm.state is State.FOLLOW:  # keep the delivery pose on the moving foot
                self._follow(update_only=True)
            return None

    def advance(self, dt_s: float) -> None:
        """Let ``dt_s`` seconds pass (the user's own actions); runs an ongoing adjustment."""
        self.poll()
        with self._lock:
            if self._adjust is not None and self._adjust.direction is not None:
                t_limit = self._adjust.time_to_limit_s()
                self._adjust.advance(dt_s)
                self._adjusted = True
                if self._adjust.at_limit:
                    self._speak("limit", direction=self.fsm.adjusting or "")
                    self.fsm.adjusting = None
                    self._note("adjust_limit", f"{t_limit:.2f}")
                self._follow(update_only=False, count_time=False)
            self.clock_s += max(0.0, dt_s)

    # ------------------------------------------------------------------ perception helpers
    def _mean_joint(self, name: str, window_s: float) -> F64 | None:
        """Mean of a joint over the last ``window_s`` of frames (relative to the newest frame)."""
        if not self._recent:
            return None
        t_last = self._recent[-1].time_s
        frames = [f for f in self._recent if f.time_s >= t_last - window_s - 1e-9]
        pts = [f.joint(name) for f in frames]
        got = [p for p in pts if p is not None]
        if not got:
            return None
        return np.mean(np.stack(got), axis=0)

    def _pointing_joints(self) -> tuple[F64, F64] | None:
        # the gesture is held while the user speaks: average the last second of frames (~10 at 10 Hz)
        e = self._mean_joint("ElbowRight", 1.0)
        w = self._mean_joint("WristRight", 1.0)
        if e is None or w is None:
            return None
        return e, w

    def available_shoes(self) -> dict[str, F64]:
        """Grasp points of the shoes the robot can take (seen on the platform, not held or delivered)."""
        seen = self._shoes()
        return {c: np.asarray(p, dtype=float) for c, p in seen.items() if c in self.fsm.available}

    def pointed_shoe(self) -> PointingEstimate | None:
        """Eqs. (1)-(3) with the user's calibration, on the last second of skeleton frames."""
        joints = self._pointing_joints()
        shoes = self.available_shoes()
        if joints is None or not shoes:
            return None
        h = float(np.mean([p[2] for p in shoes.values()]))
        p_e, p_w = joints
        try:
            p_t = pointing_target(p_e, p_w, h)  # eqs. (1)-(2)
        except PerceptionError as exc:
            p_t = np.full(3, np.nan)  # the raw ray misses the plane; only the elevation extension recovers
            if not self.profile.calibration.use_elevation:
                self._note("pointing_failed", str(exc))
                return None
        try:  # eq. (8) and eqs. (9)-(10) (or the labelled elevation extension, personalization.py)
            th_u, th_c, p_c = self.profile.calibration.target(p_e, p_w, h)
        except PerceptionError as exc:
            self._note("pointing_failed", str(exc))
            return None
        return PointingEstimate(p_t, p_c, th_u, th_c, closest_shoe(p_c, shoes))  # eq. (3)

    # ------------------------------------------------------------------ decisions -> actions
    def _dispatch(self, event: str, color: str | None, confirmed: bool = False) -> Decision:
        before_holding = self.fsm.holding
        d = self.fsm.handle(event, color, confirmed=confirmed)
        if not d.consistent:
            self.log.inconsistent_inputs += 1
        self._note("state", f"{d.before.value}->{d.after.value}")
        self._execute(d.actions, before_holding)
        if self.fsm.state is not d.after:  # a gripper report changed it (e.g. a pick that holds nothing)
            d = Decision(d.before, self.fsm.state, d.event, d.consistent, d.actions)
        if d.after is State.WAIT_POSTURE and d.before is not State.WAIT_POSTURE and self.posture.extended:
            # the leg is already out: the posture event will not come again
            return self._dispatch("extended", None)
        return d

    def _speak(self, key: str, **fields: str) -> float:
        return self.speaker.say(key, **fields).duration_s

    def _execute(self, actions: tuple[Action, ...], held_before: str | None) -> None:
        t_speech = 0.0
        t_motion = 0.0
        self._motion_base = (self.clock_s, self.robot.robot.now())
        try:
            for a in actions:
                if a.kind in ("home", "pick", "return_shoe", "follow", "release") and self._interrupt.is_set():
                    # a stop/abort was heard: nothing more moves; it is handled next (poll)
                    self._note("skipped", a.kind)
                    if a.kind == "release" or (a.kind == "pick" and
                                               self.robot.grasp_status() is not GraspStatus.HOLDING):
                        self._report(a.kind, a.arg)  # the shoe stays where it is; the state follows
                    continue
                if a.kind == "say":
                    t_speech += self._speak(str(a.arg), **dict(a.fields))
                elif a.kind == "halt":
                    self.robot.halt()
                elif a.kind == "home":
                    t_motion += self.robot.move_through([np.array(self.config.motion.home_m)])
                elif a.kind == "pick":
                    t_motion += self._pick(str(a.arg))
                elif a.kind == "return_shoe":
                    t_motion += self._return(str(a.arg))
                elif a.kind == "follow":
                    t_motion += self._follow(update_only=False)
                elif a.kind == "release":
                    t_motion += self.robot.open_gripper()
                    self._report("release", a.arg)
                    if self.fsm.holding is not None:
                        continue
                    self._note("released", held_before or "")
                    if self._adjusted and self._adjust is not None and self.store is not None and self.user:
                        self.profile = self.profile.with_offset(self._adjust.offset)
                        save_profile(self.store, self.user, self.profile)
                        t_speech += self._speak("adjust_saved")
                    elif self._adjusted and self._adjust is not None:
                        self.profile = self.profile.with_offset(self._adjust.offset)
                    self._adjust = None
                    self._adjusted = False
                elif a.kind == "start_adjust":
                    if self._adjust is None:
                        self._adjust = Adjustment(self.profile.offset, self.config.delivery)
                    self._adjust.start(str(a.arg))
                elif a.kind == "stop_adjust":
                    if self._adjust is not None:
                        self._adjust.stop()
                elif a.kind == "calibration_start":
                    self._calibration = CalibrationRoutine(self.config.scene.colors)
                elif a.kind == "calibration_sample":
                    self._calibration_sample()
                elif a.kind == "calibration_finish":
                    if self._calibration is not None and self._calibration.done:
                        cal = self._calibration.result()
                        self.profile = self.profile.with_calibration(cal)
                        self._note("calibrated", f"A={cal.a:.3f} B={cal.b_rad:.3f}")
                        if self.store is not None and self.user:
                            save_profile(self.store, self.user, self.profile)
                    self._calibration = None
                elif a.kind == "calibration_cancel":
                    self._calibration = None
        finally:
            self._motion_base = None
        self.clock_s += max(t_speech, t_motion)

    def _report(self, action: str, color: str | None) -> None:
        """Tell the decision module what the gripper holds after ``action`` (the robot's grasp status)."""
        holding = self.robot.grasp_status() is GraspStatus.HOLDING
        d = self.fsm.gripper_report(action, color, holding)
        self._note("gripper", f"{action} {color or ''} {'holding' if holding else 'empty'}")
        for a in d.actions:
            if a.kind == "say":
                self._speak(str(a.arg), **dict(a.fields))

    def _calibration_sample(self) -> None:
        routine = self._calibration
        joints = self._pointing_joints()
        if routine is None or routine.next_shoe is None:
            return
        shoe = routine.next_shoe
        p_s = self._shoes().get(shoe)
        if joints is None or p_s is None:
            # no usable sample: the FSM already counted it; repeat this shoe
            self.fsm.calibration_index = max(0, self.fsm.calibration_index - 1)
            self._speak("no_pointing")
            return
        routine.add_gesture(joints[0], joints[1], p_s)  # Algorithm 1, lines 7-10 (+ elevations)

    def _pick(self, color: str) -> float:
        """Approach, grasp and lift the shoe; the grasp status decides whether it is held (reported)."""
        if self.robot.grasp_status() is GraspStatus.HOLDING:
            # the held shoe was not put back (its return was interrupted): nothing to pick with
            self._note("skipped", "pick")
            return 0.0
        p = self._shoes().get(color)
        if p is None:
            self._speak("not_found", color=color)
            self._report("pick", color)
            return 0.0
        self._grasp_points[color] = np.asarray(p, dtype=float)
        self.log.picks += 1
        self._note("pick", color)
        pts = approach_waypoints(p, self.config.motion.approach_height_m)
        t = self.robot.move_through(pts)
        if not self._interrupt.is_set():
            t += self.robot.close_gripper()
            if self.robot.grasp_status() is GraspStatus.CLOSED_EMPTY:
                self._note("missed", color)
                t += self.robot.open_gripper()  # a missed grasp: do not carry a closed, empty gripper
        if not self._interrupt.is_set():
            t += self.robot.move_through([pts[0], np.array(self.config.motion.home_m)])
        self._report("pick", color)
        return t

    def _return(self, color: str) -> float:
        self.log.wrong_picks += 1
        self._note("return", color)
        # where it was picked up (else where the platform's shoe of that colour stands)
        p = self._grasp_points.get(color)
        if p is None:
            p = np.asarray(self.config.scene.shoe_positions()[color], dtype=float)
        t = self.robot.put_back(p)
        self._report("return_shoe", color)
        return t

    def delivery_target(self) -> F64 | None:
        """Eq. (7) target from the latest tracked ankle and knee with the current offsets."""
        a = self._mean_joint("AnkleRight", FOLLOW_WINDOW_S)
        k = self._mean_joint("KneeRight", FOLLOW_WINDOW_S)
        if a is None or k is None or float(np.hypot(*(a - k)[:2])) < MIN_SHANK_XY_M:
            return None
        off = self._adjust.offset if self._adjust is not None else self.profile.offset
        return delivery_position(a, k, off)

    def _follow(self, update_only: bool, count_time: bool = True) -> float:
        target = self.delivery_target()
        if target is None:
            if not update_only and not self._recent:
                self._speak("no_user")
            return 0.0  # hold until the tracked shank gives a trustworthy direction
        if update_only and np.linalg.norm(target - self.robot.tip_position()) < FOLLOW_DEADBAND_M:
            return 0.0
        own = self._motion_base is None  # a follow update or an adjustment step: its own motion
        if own:
            self._motion_base = (self.clock_s, self.robot.robot.now())
        try:
            t = self.robot.move_through([target])
        finally:
            if own:
                self._motion_base = None
        if update_only and count_time:
            self.clock_s += t
        return t

    @property
    def delivery_offset(self) -> DeliveryOffset:
        """The offsets used now (adjusted during this delivery, else the profile's)."""
        return self._adjust.offset if self._adjust is not None else self.profile.offset

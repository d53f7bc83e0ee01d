"""Decision-making module of the shoe assistant (seed 002, §II-C8, Fig. 6): an eight-state machine.

States (the paper's eight): ``abort``, ``stop``, ``pick``, ``wait_posture``, ``follow``, ``wait_finish``,
``finish``, ``pointing``. Events: the Table II tags (``start``, ``pointing``, ``take``/colour, ``dress``,
directions, ``stop``, ``ok``, ``abort``) and the posture events ``extended`` / ``withdrawn``.

Fig. 6 is a diagram the text only summarises, so the transitions below are our reading of §II-C and
§IV-A (docs/shoe.md lists them as a table):

- ``abort`` is the initial state: robot at home, task not started. "abort" leads here from every state
  (the robot halts, stops any adjustment or calibration and returns home).
- "stop" is honoured from every state: it ends an adjustment (Algorithm 2) if one is running; otherwise it
  halts the robot: ``follow`` -> ``wait_finish`` (the user can put the foot in, §IV-A step 5),
  ``pointing`` -> ``stop`` (calibration cancelled), ``wait_finish`` stays, every other state -> ``stop``.
- ``stop`` (robot halted, waiting for an instruction) is also where "begin" leads: "ready to help",
  waiting for a shoe selection.
- "take the {color} shoe" / "take this shoe" (after "begin") -> ``pick``, also from ``pick`` and
  ``wait_posture`` to correct a wrong shoe (the held one is put back first); an unavailable shoe keeps the
  state.
- "dress me" with a shoe in the gripper -> ``wait_posture``; leg extended -> ``follow`` (approach and
  follow the foot); "stop" -> ``wait_finish``; "that's ok" -> ``finish`` (release, home, the shoe is no
  longer available); the leg withdrawn in ``wait_posture``/``follow``/``wait_finish`` (also during an
  adjustment, which it ends) -> back home holding the shoe (``pick``), waiting for the next instruction
  (§II-C5); "dress me" starts the delivery again.
- "move {direction}" in ``follow``/``wait_finish`` starts Algorithm 2 until "stop".
- "calibrate pointing" with an empty gripper -> ``pointing`` (Algorithm 1); each "that's ok" records the
  pointing at the next shoe; after the fourth -> ``stop``.
- Anything else is inconsistent: the state is kept and the robot says why.

The module is pure: :meth:`DecisionModule.handle` returns the actions for the session to execute.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from dressbot.hri.grammar import COLORS, DIRECTIONS


class State(StrEnum):
    """The eight states of Fig. 6."""

    ABORT = "abort"
    STOP = "stop"
    PICK = "pick"
    WAIT_POSTURE = "wait_posture"
    FOLLOW = "follow"
    WAIT_FINISH = "wait_finish"
    FINISH = "finish"
    POINTING = "pointing"


#: events besides the Table II tags
POSTURE_EVENTS = ("extended", "withdrawn")


@dataclass(frozen=True)
class Action:
    """One thing the session must do.

    Kinds: ``halt``, ``home``, ``pick`` (arg: colour), ``return_shoe`` (arg: colour), ``follow``,
    ``release``, ``start_adjust`` (arg: direction), ``stop_adjust``, ``calibration_start``,
    ``calibration_sample``, ``calibration_finish``, ``calibration_cancel``, ``say`` (arg: vocabulary key,
    fields: its fields).
    """

    kind: str
    arg: str | None = None
    fields: tuple[tuple[str, str], ...] = ()


def _say(key: str, **fields: str) -> Action:
    return Action("say", key, tuple(sorted(fields.items())))


@dataclass(frozen=True)
class Decision:
    """Outcome of one event: the state change, whether the input was consistent, and the actions."""

    before: State
    after: State
    event: str
    consistent: bool
    actions: tuple[Action, ...]


@dataclass
class DecisionModule:
    """The finite-state machine with its context.

    Attributes:
        state: current state.
        started: "begin" was said since the last abort.
        holding: colour of the shoe in the gripper (None: empty).
        available: shoes on the platform.
        adjusting: direction of a running adjustment (None: not adjusting).
        calibration_order: the shoes of Algorithm 1, in order.
        calibration_index: how many calibration samples were taken.
    """

    state: State = State.ABORT
    started: bool = False
    holding: str | None = None
    available: set[str] = field(default_factory=lambda: set(COLORS))
    adjusting: str | None = None
    calibration_order: tuple[str, ...] = COLORS
    calibration_index: int = 0
    history: list[Decision] = field(default_factory=list)

    def _decide(self, event: str, after: State, actions: list[Action], consistent: bool = True) -> Decision:
        d = Decision(self.state, after, event, consistent, tuple(actions))
        self.state = after
        self.history.append(d)
        return d

    def _reject(self, event: str, key: str, **fields: str) -> Decision:
        return self._decide(event, self.state, [_say(key, **fields)], consistent=False)

    def handle(self, event: str, color: str | None = None) -> Decision:
        """Process one event.

        Args:
            event: a Table II tag, ``"extended"`` or ``"withdrawn"``.
            color: for ``"take"`` (take this shoe) the shoe selected by pointing; None if pointing failed.
        """
        s = self.state
        if event == "abort":
            acts = [Action("halt")]
            if self.adjusting:
                acts.append(Action("stop_adjust"))
            if s is State.POINTING:
                acts.append(Action("calibration_cancel"))
            acts += [_say("aborting"), Action("home")]
            self.adjusting = None
            self.started = False
            self.calibration_index = 0
            return self._decide(event, State.ABORT, acts)
        if event == "stop":
            return self._stop()
        if event in POSTURE_EVENTS:
            return self._posture(event)
        if event == "start":
            if s in (State.ABORT, State.STOP, State.FINISH):
                self.started = True
                return self._decide(event, State.STOP, [_say("ready")])
            return self._reject(event, "not_now")
        if event == "take" or event in COLORS:
            return self._take(event, color if event == "take" else event)
        if event == "dress":
            if s in (State.PICK, State.STOP) and self.holding is not None:
                return self._decide(event, State.WAIT_POSTURE, [_say("extend_foot")])
            if self.holding is None and s in (State.ABORT, State.STOP, State.FINISH, State.PICK):
                return self._reject(event, "no_shoe")
            return self._reject(event, "not_now")
        if event in DIRECTIONS:
            if s in (State.FOLLOW, State.WAIT_FINISH):
                self.adjusting = event
                return self._decide(event, s, [Action("start_adjust", event), _say("moving", direction=event)])
            return self._reject(event, "not_now")
        if event == "ok":
            if s is State.WAIT_FINISH:
                acts = []
                if self.adjusting:
                    acts.append(Action("stop_adjust"))
                    self.adjusting = None
                acts += [_say("releasing"), Action("release"), Action("home")]
                if self.holding is not None:
                    self.available.discard(self.holding)
                self.holding = None
                return self._decide(event, State.FINISH, acts)
            if s is State.POINTING:
                self.calibration_index += 1
                acts = [Action("calibration_sample"), _say("ok")]
                if self.calibration_index >= len(self.calibration_order):
                    self.calibration_index = 0
                    acts += [Action("calibration_finish"), _say("calibration_done")]
                    return self._decide(event, State.STOP, acts)
                nxt = self.calibration_order[self.calibration_index]
                return self._decide(event, s, [*acts, _say("calibration_point", color=nxt)])
            return self._reject(event, "not_now")
        if event == "pointing":
            if s in (State.ABORT, State.STOP, State.FINISH) and self.holding is None:
                self.calibration_index = 0
                first = self.calibration_order[0]
                return self._decide(event, State.POINTING, [
                    Action("calibration_start"), _say("calibration_start"), _say("calibration_point", color=first)])
            return self._reject(event, "not_now")
        return self._reject(event, "repeat")

    def _stop(self) -> Decision:
        s = self.state
        if self.adjusting is not None:
            self.adjusting = None
            return self._decide("stop", s, [Action("stop_adjust"), _say("stopped")])
        if s is State.FOLLOW:
            return self._decide("stop", State.WAIT_FINISH, [Action("halt"), _say("insert")])
        if s is State.WAIT_FINISH:
            return self._decide("stop", s, [Action("halt"), _say("stopped")])
        if s is State.POINTING:
            self.calibration_index = 0
            return self._decide("stop", State.STOP, [Action("halt"), Action("calibration_cancel"),
                                                     _say("calibration_cancelled")])
        return self._decide("stop", State.STOP, [Action("halt"), _say("stopped")])

    def _posture(self, event: str) -> Decision:
        s = self.state
        if event == "extended" and s is State.WAIT_POSTURE:
            return self._decide(event, State.FOLLOW, [_say("following"), Action("follow")])
        if event == "withdrawn" and s in (State.WAIT_POSTURE, State.FOLLOW, State.WAIT_FINISH):
            # §II-C5: "if the user withdraws the foot, the robot returns to the home position and waits
            # for the next instruction" -- also while waiting for the posture (dressing was requested)
            acts = [Action("halt")]
            if self.adjusting:
                acts.append(Action("stop_adjust"))
                self.adjusting = None
            return self._decide(event, State.PICK, [*acts, _say("going_home"), Action("home")])
        # posture changes outside the delivery are not commands: no state change, nothing said
        return self._decide(event, s, [], consistent=True)

    def _take(self, event: str, color: str | None) -> Decision:
        s = self.state
        if s not in (State.ABORT, State.STOP, State.FINISH, State.PICK, State.WAIT_POSTURE):
            return self._reject(event, "not_now")
        if not self.started:
            return self._reject(event, "say_begin")
        if color is None:
            return self._reject(event, "no_pointing")
        if color == self.holding:
            return self._decide(event, State.PICK, [_say("taking", color=color)])
        if color not in self.available:
            return self._reject(event, "unavailable", color=color)
        acts: list[Action] = []
        if self.holding is not None:
            acts.append(Action("return_shoe", self.holding))
            self.available.add(self.holding)
        key = "taking_pointed" if event == "take" else "taking"
        acts += [_say(key, color=color), Action("pick", color)]
        self.available.discard(color)
        self.holding = color
        return self._decide(event, State.PICK, acts)

"""Every transition of the decision module (Fig. 6), including stop and abort from every state."""

from __future__ import annotations

import pytest

from dressbot.tasks.shoe.fsm import DecisionModule, State

S = State

#: events that lead to each state from a fresh module
PATHS: dict[State, list[tuple[str, str | None]]] = {
    S.ABORT: [],
    S.STOP: [("start", None)],
    S.PICK: [("start", None), ("blue", None)],
    S.WAIT_POSTURE: [("start", None), ("blue", None), ("dress", None)],
    S.FOLLOW: [("start", None), ("blue", None), ("dress", None), ("extended", None)],
    S.WAIT_FINISH: [("start", None), ("blue", None), ("dress", None), ("extended", None), ("stop", None)],
    S.FINISH: [("start", None), ("blue", None), ("dress", None), ("extended", None), ("stop", None), ("ok", None)],
    S.POINTING: [("pointing", None)],
}


def at(state: State) -> DecisionModule:
    fsm = DecisionModule()
    for ev, color in PATHS[state]:
        fsm.handle(ev, color)
    assert fsm.state is state
    return fsm


def kinds(decision) -> list[str]:  # type: ignore[no-untyped-def]
    return [a.kind for a in decision.actions]


def said(decision) -> list[str]:  # type: ignore[no-untyped-def]
    return [a.arg for a in decision.actions if a.kind == "say"]


@pytest.mark.parametrize("state", list(State))
def test_abort_from_every_state(state: State) -> None:
    fsm = at(state)
    d = fsm.handle("abort")
    assert fsm.state is S.ABORT and d.consistent
    assert kinds(d)[0] == "halt" and "home" in kinds(d)
    assert not fsm.started and fsm.adjusting is None
    if state is S.POINTING:
        assert "calibration_cancel" in kinds(d)


STOP_TARGET = {S.ABORT: S.STOP, S.STOP: S.STOP, S.PICK: S.STOP, S.WAIT_POSTURE: S.STOP, S.FOLLOW: S.WAIT_FINISH,
               S.WAIT_FINISH: S.WAIT_FINISH, S.FINISH: S.STOP, S.POINTING: S.STOP}


@pytest.mark.parametrize("state", list(State))
def test_stop_from_every_state(state: State) -> None:
    fsm = at(state)
    d = fsm.handle("stop")
    assert fsm.state is STOP_TARGET[state] and d.consistent
    assert "halt" in kinds(d)


@pytest.mark.parametrize("state", [S.FOLLOW, S.WAIT_FINISH])
def test_stop_ends_an_adjustment_first(state: State) -> None:
    fsm = at(state)
    d = fsm.handle("forward")
    assert fsm.state is state and fsm.adjusting == "forward" and kinds(d)[0] == "start_adjust"
    d = fsm.handle("stop")
    assert fsm.state is state and fsm.adjusting is None and kinds(d)[0] == "stop_adjust"


#: (state, event, colour) -> expected next state for every consistent transition
CONSISTENT = {
    (S.ABORT, "start", None): S.STOP,
    (S.STOP, "start", None): S.STOP,
    (S.FINISH, "start", None): S.STOP,
    (S.STOP, "blue", None): S.PICK,
    (S.STOP, "green", None): S.PICK,
    (S.STOP, "take", "red"): S.PICK,
    (S.FINISH, "green", None): S.PICK,
    (S.PICK, "green", None): S.PICK,  # choice correction
    (S.PICK, "blue", None): S.PICK,  # the held shoe again
    (S.WAIT_POSTURE, "green", None): S.PICK,
    (S.WAIT_POSTURE, "blue", None): S.PICK,
    (S.PICK, "take", "red"): S.PICK,
    (S.WAIT_POSTURE, "take", "red"): S.PICK,
    (S.FINISH, "take", "red"): S.PICK,
    (S.PICK, "dress", None): S.WAIT_POSTURE,
    (S.WAIT_POSTURE, "extended", None): S.FOLLOW,
    (S.WAIT_POSTURE, "withdrawn", None): S.PICK,
    (S.FOLLOW, "withdrawn", None): S.PICK,
    (S.WAIT_FINISH, "withdrawn", None): S.PICK,
    **{(st, d, None): st for st in (S.FOLLOW, S.WAIT_FINISH) for d in ("forward", "back", "up", "down")},
    (S.WAIT_FINISH, "ok", None): S.FINISH,
    (S.ABORT, "pointing", None): S.POINTING,
    (S.STOP, "pointing", None): S.POINTING,
    (S.FINISH, "pointing", None): S.POINTING,
    (S.POINTING, "ok", None): S.POINTING,
}

EVENTS: list[tuple[str, str | None]] = [
    ("start", None), ("pointing", None), ("take", "red"), ("take", None), ("blue", None), ("green", None),
    ("dress", None), ("forward", None), ("up", None), ("back", None), ("ok", None), ("extended", None),
    ("withdrawn", None),
]


@pytest.mark.parametrize("state", list(State))
@pytest.mark.parametrize(("event", "color"), EVENTS)
def test_transition_table(state: State, event: str, color: str | None) -> None:
    fsm = at(state)
    d = fsm.handle(event, color)
    want = CONSISTENT.get((state, event, color))
    if want is not None:
        assert d.consistent and fsm.state is want, (state, event, color, fsm.state)
    elif event in ("extended", "withdrawn"):
        # posture changes outside the delivery are ignored silently
        assert fsm.state is state and d.actions == ()
    else:
        # inconsistent input: the state is kept and the robot says why
        assert not d.consistent and fsm.state is state
        assert len(said(d)) == 1


def test_take_before_begin_asks_for_begin() -> None:
    fsm = DecisionModule()
    d = fsm.handle("blue")
    assert fsm.state is S.ABORT and said(d) == ["say_begin"]


def test_correction_returns_the_wrong_shoe() -> None:
    fsm = at(S.PICK)
    d = fsm.handle("green")
    assert [(a.kind, a.arg) for a in d.actions if a.kind in ("return_shoe", "pick")] == [
        ("return_shoe", "blue"), ("pick", "green")]
    assert fsm.holding == "green" and "blue" in fsm.available and "green" not in fsm.available


def test_delivered_shoe_is_no_longer_available() -> None:
    fsm = at(S.FINISH)
    assert fsm.holding is None and "blue" not in fsm.available
    fsm.handle("start")
    d = fsm.handle("blue")
    assert fsm.state is S.STOP and said(d) == ["unavailable"]
    fsm.handle("green")
    assert fsm.state is S.PICK


def test_pointing_without_a_target_keeps_the_state() -> None:
    fsm = at(S.STOP)
    d = fsm.handle("take", None)
    assert fsm.state is S.STOP and said(d) == ["no_pointing"]


def test_dress_without_shoe() -> None:
    fsm = at(S.STOP)
    d = fsm.handle("dress")
    assert fsm.state is S.STOP and said(d) == ["no_shoe"]


def test_calibration_takes_four_samples_in_order() -> None:
    fsm = at(S.POINTING)
    samples = 0
    for i in range(4):
        d = fsm.handle("ok")
        samples += kinds(d).count("calibration_sample")
        if i < 3:
            assert fsm.state is S.POINTING
            point = [a for a in d.actions if a.arg == "calibration_point"][0]
            assert dict(point.fields)["color"] == fsm.calibration_order[i + 1]
    assert samples == 4 and fsm.state is S.STOP and "calibration_finish" in kinds(d)


def test_ok_releases_and_goes_home() -> None:
    fsm = at(S.WAIT_FINISH)
    fsm.handle("down")
    d = fsm.handle("ok")
    assert kinds(d)[:1] == ["stop_adjust"] and "release" in kinds(d) and kinds(d)[-1] == "home"


@pytest.mark.parametrize(("state", "adjusting"), [
    (S.WAIT_POSTURE, False), (S.FOLLOW, False), (S.FOLLOW, True), (S.WAIT_FINISH, False), (S.WAIT_FINISH, True)])
def test_withdrawn_foot_sends_the_robot_home_holding_the_shoe(state: State, adjusting: bool) -> None:
    fsm = at(state)
    if adjusting:
        fsm.handle("forward")
        assert fsm.adjusting == "forward"
    d = fsm.handle("withdrawn")
    assert fsm.state is S.PICK and fsm.holding == "blue" and fsm.adjusting is None
    assert kinds(d)[0] == "halt" and kinds(d)[-1] == "home" and ("stop_adjust" in kinds(d)) is adjusting
    assert "going_home" in said(d)
    # the robot waits for the next instruction: extending again does nothing, "dress me" restarts
    assert fsm.handle("extended").after is S.PICK
    assert fsm.handle("dress").after is S.WAIT_POSTURE
    assert fsm.handle("extended").after is S.FOLLOW


@pytest.mark.parametrize("state", [S.ABORT, S.STOP, S.PICK, S.FINISH, S.POINTING])
def test_withdrawn_foot_outside_the_delivery_changes_nothing(state: State) -> None:
    fsm = at(state)
    d = fsm.handle("withdrawn")
    assert fsm.state is state and d.actions == () and d.consistent

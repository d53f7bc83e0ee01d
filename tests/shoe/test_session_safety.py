"""Safe interaction of the assistant session (issue 15) on the kinematic WAM, in simulated time: a "stop"
heard during a motion halts the arm within one control period, an interrupted pick, delivery or release
leaves the task state and the gripper consistent, and the read-back policy."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.hri.grammar import Command, parse_text
from dressbot.sim.interfaces import GraspStatus
from dressbot.sim.motion import REACHED_TOLERANCE_RAD
from dressbot.tasks.shoe.assist import ScriptRunner
from dressbot.tasks.shoe.backends import KinematicShoeBackend
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.dialogue import ConfirmationPolicy, HeardCommand, ScriptedCommands, save_policy
from dressbot.tasks.shoe.fsm import State
from dressbot.tasks.shoe.session import AssistantSession
from dressbot.usermodel.store import ProfileStore

CFG = AssistConfig()


def cmd(text: str) -> Command:
    c = parse_text(text)
    assert c is not None, text
    return c


def make(period_s: float = 0.02, backend: KinematicShoeBackend | None = None, **kw):  # type: ignore[no-untyped-def]
    """(session, backend, scripted command source) on the kinematic WAM."""
    if backend is None:
        backend = KinematicShoeBackend(CFG, control_period_s=period_s)
    else:
        backend.reset()
    src = ScriptedCommands()
    return AssistantSession(CFG, robot=backend.motion, commands=src, **kw), backend, src


def say(s: AssistantSession, *texts: str) -> None:
    for t in texts:
        s.handle_command(cmd(t), heard=t)


def record_steps(s: AssistantSession, backend: KinematicShoeBackend) -> list[tuple[float, np.ndarray]]:
    """Wrap the robot's step: (session time after the step, the velocity command that drove it)."""
    robot = backend.robot
    arm = robot.arm("arm")
    orig: Callable[[], None] = robot.step
    out: list[tuple[float, np.ndarray]] = []

    def step() -> None:
        c = arm.commanded_velocity()
        orig()
        out.append((s.now_s(), c))

    robot.step = step  # type: ignore[method-assign]
    return out


def consistent(s: AssistantSession, backend: KinematicShoeBackend) -> None:
    """The invariant: the task holds a shoe iff the gripper reports holding it, and it is that shoe."""
    gripper_holding = s.robot.grasp_status() is GraspStatus.HOLDING
    assert (s.fsm.holding is not None) == gripper_holding, (s.fsm.holding, s.robot.grasp_status())
    assert s.fsm.holding == backend.carried_shoe()  # oracle: the shoe really in the gripper
    assert s.fsm.holding not in s.fsm.available


# ---------------------------------------------------------------- stop mid-motion, in simulated time
@pytest.mark.parametrize("period_s", [0.01, 0.02])
@pytest.mark.parametrize("into_s", [0.31, 1.705])
def test_stop_heard_during_a_pick_halts_within_one_control_period(period_s: float, into_s: float) -> None:
    s, backend, src = make(period_s)
    say(s, "begin", "take the red shoe")
    assert s.fsm.pending is not None
    steps = record_steps(s, backend)
    t_stop = s.now_s() + into_s
    src.add(HeardCommand(t_stop, cmd("stop"), "stop"))
    say(s, "yes")
    arm = backend.robot.arm("arm")
    # the arm was moving when the stop was heard, and stopped within one control period of it
    moving = [t for t, c in steps if np.any(c != 0.0)]
    assert moving and moving[0] < t_stop
    assert t_stop - 1e-9 <= moving[-1] < t_stop + period_s
    assert len(s.log.stop_latencies_s) == 1 and 0.0 <= s.log.stop_latencies_s[0] < period_s
    # zero command and velocity now; the arm holds where it stopped
    np.testing.assert_array_equal(arm.commanded_velocity(), 0.0)
    np.testing.assert_array_equal(arm.qd(), 0.0)
    q = arm.q()
    for _ in range(5):
        backend.robot.step()
    np.testing.assert_array_equal(arm.q(), q)
    # the interrupted pick never closed the gripper: nothing held, the red shoe still on the platform
    assert s.robot.grasps == [] and s.state is State.STOP
    assert s.fsm.holding is None and "red" in s.fsm.available
    consistent(s, backend)
    say(s, "dress me")
    assert s.speaker.history[-1].key == "no_shoe" and s.state is State.STOP
    say(s, "take the red shoe", "yes")  # it can be taken again
    assert s.fsm.holding == "red"
    consistent(s, backend)


def test_kinematic_halt_zeroes_the_velocity_and_holds() -> None:
    backend = KinematicShoeBackend(CFG, control_period_s=0.02)
    arm = backend.robot.arm("arm")
    arm.command_joint_velocities(np.full(7, 0.1))
    backend.robot.step()
    assert np.all(arm.qd() != 0.0)
    arm.halt()
    np.testing.assert_array_equal(arm.commanded_velocity(), 0.0)
    np.testing.assert_array_equal(arm.qd(), 0.0)
    q = arm.q()
    backend.robot.step()
    np.testing.assert_array_equal(arm.q(), q)


def test_script_after_line_stops_the_pick() -> None:
    s, backend, _ = make()
    r = ScriptRunner(s, seed=1)
    for line in ["begin", "take the blue shoe", "after 0.5 stop", "yes"]:
        r.run_line(line)
    assert s.state is State.STOP and s.fsm.holding is None and "blue" in s.fsm.available
    assert len(s.log.stop_latencies_s) == 1
    consistent(s, backend)


def _grasp_time(backend: KinematicShoeBackend) -> tuple[float, float]:
    """(session time from "yes" to the gripper's closing, to the end of the pick) of an uninterrupted pick."""
    s, backend, _ = make(backend=backend)
    say(s, "begin", "take the red shoe")
    t0 = s.clock_s
    arm = backend.robot.arm("arm")
    closed: list[float] = []
    orig = arm.close_gripper

    def close() -> None:
        closed.append(s.now_s())
        orig()

    arm.close_gripper = close  # type: ignore[method-assign]
    say(s, "yes")
    del arm.close_gripper
    assert len(closed) == 1
    return closed[0] - t0, s.clock_s - t0


@pytest.mark.parametrize("event", ["stop", "abort"])
def test_pick_interrupted_before_or_after_the_grasp_stays_consistent(event: str) -> None:
    backend = KinematicShoeBackend(CFG, control_period_s=0.02)
    t_close, t_end = _grasp_time(backend)
    assert 0.5 < t_close < t_end - 1.5  # approach, close (1 s), lift
    outcomes = []
    for t in (0.5 * t_close, t_close - 0.05, t_close + 0.5, t_close + 1.2):
        s, backend, src = make(backend=backend)
        say(s, "begin", "take the red shoe")
        src.add(HeardCommand(s.now_s() + t, cmd(event), event))
        say(s, "yes")
        consistent(s, backend)
        assert s.state is (State.STOP if event == "stop" else State.ABORT)
        outcomes.append(s.fsm.holding)
    # before the gripper closed: nothing held; after it closed (it finishes its stroke): the shoe is held
    assert outcomes == [None, None, "red", "red"]


def _deliver_to_follow(s: AssistantSession, r: ScriptRunner) -> None:
    for line in ["begin", "take the blue shoe", "yes", "dress me", "yes"]:
        r.run_line(line)
    assert s.state is State.WAIT_POSTURE


def _follow_start_s(backend: KinematicShoeBackend) -> float:
    """Session time at which the arm starts towards the foot in an uninterrupted run (the first frames
    of the extending leg give no trustworthy shank direction, so it starts after the state follow)."""
    s, backend, _ = make(backend=backend)
    r = ScriptRunner(s, seed=2)
    _deliver_to_follow(s, r)
    steps = record_steps(s, backend)
    r.run_line("extend")
    r.run_line("wait 2")
    return next(t for t, c in steps if np.any(c != 0.0))


def test_stop_during_the_approach_to_the_foot_waits_holding_the_shoe() -> None:
    backend = KinematicShoeBackend(CFG, control_period_s=0.02)
    t_follow = _follow_start_s(backend)
    s, backend, src = make(backend=backend)
    r = ScriptRunner(s, seed=2)  # the same user and noise: the same times
    _deliver_to_follow(s, r)
    src.add(HeardCommand(t_follow + 0.5, cmd("stop"), "stop"))
    r.run_line("extend")
    r.run_line("wait 2")
    assert s.state is State.WAIT_FINISH and len(s.log.stop_latencies_s) == 1
    assert s.fsm.holding == "blue"
    target = s.delivery_target()
    assert target is not None and np.linalg.norm(s.robot.tip_position() - target) > 0.05  # stopped short
    consistent(s, backend)


def test_abort_during_the_return_home_after_a_release() -> None:
    s, backend, src = make()
    r = ScriptRunner(s, seed=2)
    _deliver_to_follow(s, r)
    for line in ["extend", "wait 1", "stop", "that's ok"]:
        r.run_line(line)
    src.add(HeardCommand(s.now_s() + 1.3, cmd("abort"), "abort"))  # the gripper opens in 1 s, then home
    r.run_line("yes")
    assert s.state is State.ABORT and s.fsm.holding is None and "blue" not in s.fsm.available
    assert s.robot.releases == [GraspStatus.HOLDING]
    consistent(s, backend)


def test_commands_heard_during_a_motion_are_handled_after_it() -> None:
    s, backend, src = make()
    say(s, "begin", "take the red shoe")
    src.add(HeardCommand(s.now_s() + 0.5, cmd("dress me"), "dress me"))
    say(s, "yes")
    assert s.fsm.holding == "red" and s.fsm.pending is not None and s.fsm.pending.event == "dress"
    assert s.state is State.PICK


# ---------------------------------------------------------------- property: holding <=> gripper holding
LINES = ["begin", "take the red shoe", "take the blue shoe", "yes", "no", "dress me", "extend", "withdraw",
         "stop", "that's ok", "abort", "move up", "wait 0.5"]


@pytest.fixture(scope="module")
def shared_backend() -> KinematicShoeBackend:
    return KinematicShoeBackend(CFG, control_period_s=0.05)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(LINES),
                          st.one_of(st.none(), st.tuples(st.sampled_from(["stop", "abort", "stop!"]),
                                                         st.floats(0.0, 6.0)))),
                min_size=3, max_size=9))
def test_task_state_matches_the_gripper_after_every_step(
        shared_backend: KinematicShoeBackend, steps: list[tuple[str, tuple[str, float] | None]]) -> None:
    s, backend, _ = make(backend=shared_backend)
    r = ScriptRunner(s, seed=0)
    for line, interrupt in [("begin", None), ("take the red shoe", None), ("yes", ("stop", 2.0)), *steps]:
        if interrupt is not None:
            what, after = interrupt
            if what == "stop!":  # a request from another thread, arriving before the line
                s.request_stop()
            else:
                r.run_line(f"after {after:.2f} {what}")
        r.run_line(line)
        consistent(s, backend)
        assert set(s.fsm.available) | {s.fsm.holding} - {None} <= set(CFG.scene.colors)
        if s.state in (State.WAIT_POSTURE, State.FOLLOW, State.WAIT_FINISH):
            assert s.fsm.holding is not None  # a delivery always carries a shoe


# ---------------------------------------------------------------- the read-back policy
def test_typed_and_low_confidence_commands_are_read_back() -> None:
    s, _, _ = make(policy=ConfirmationPolicy(0.8))
    say(s, "begin")
    s.handle_command(cmd("take the red shoe"), confidence=None)
    assert s.fsm.pending is not None and s.robot.grasps == []
    s.handle_command(cmd("take the red shoe"), confidence=0.8)  # not above the threshold
    assert s.fsm.pending is not None and s.robot.grasps == [] and s.log.confirmations_asked == 2


def test_a_users_policy_skips_the_read_back_above_its_confidence(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    from dressbot.hri import speech

    # the session's use of a policy, with no recogniser floor (the shipped floor, 1.0, allows no skipping)
    monkeypatch.setattr(speech, "SKIP_CONFIRMATION_MIN_CONFIDENCE", None, raising=False)
    store = ProfileStore(tmp_path / "p.db")
    save_policy(store, "ana", ConfirmationPolicy(0.8))
    s, backend, _ = make(store=store, user="ana")
    assert s.policy == ConfirmationPolicy(0.8)
    say(s, "begin")
    s.handle_command(cmd("take the red shoe"), confidence=0.999)  # above ana's 0.8
    assert s.fsm.pending is None and s.fsm.holding == "red" and s.log.confirmations_skipped == 1
    s.handle_command(cmd("dress me"), confidence=0.5)
    assert s.fsm.pending is not None and s.state is State.PICK
    other, _, _ = make(store=store, user="bob")  # nothing stored: always read back
    assert other.policy == ConfirmationPolicy(None)


def test_without_read_back_the_paper_fsm_runs_commands_at_once() -> None:
    backend = KinematicShoeBackend(CFG, control_period_s=0.02)
    s = AssistantSession(AssistConfig(confirm_motion=False), robot=backend.motion)
    say(s, "begin", "take the red shoe")
    assert s.fsm.holding == "red" and s.log.confirmations_asked == 0


def test_pointing_while_a_question_is_pending_asks_about_the_pointed_shoe() -> None:
    s, backend, _ = make()
    r = ScriptRunner(s, seed=1)
    for line in ["begin", "take the red shoe", "point green", "take this shoe"]:
        r.run_line(line)
    assert s.fsm.pending is not None and s.fsm.pending.color == "green"
    assert s.speaker.history[-1].key == "confirm_take_pointed"
    r.run_line("yes")
    assert s.fsm.holding == "green" and "red" in s.fsm.available
    consistent(s, backend)


def test_stop_heard_during_a_pick_on_the_mujoco_wam() -> None:
    from dressbot.tasks.shoe.backends import SimShoeBackend

    backend = SimShoeBackend(CFG, timestep_s=0.004, control_period_s=0.02)
    src = ScriptedCommands()
    s = AssistantSession(CFG, robot=backend.motion, commands=src)
    say(s, "begin", "take the red shoe")
    src.add(HeardCommand(s.now_s() + 1.0, cmd("stop"), "stop"))
    say(s, "yes")
    assert len(s.log.stop_latencies_s) == 1 and 0.0 <= s.log.stop_latencies_s[0] < 0.02
    assert s.state is State.STOP and s.fsm.holding is None and backend.carried_shoe() is None
    assert s.robot.grasp_status() is GraspStatus.OPEN and "red" in s.fsm.available
    arm = backend.robot.arm("arm")
    q = arm.q()
    for _ in range(10):  # the halted arm holds (joint servos at the halt position)
        backend.robot.step()
    # within the joint moves' own reach tolerance (2 mrad; measured 0.3 mrad over 0.2 s after the halt)
    assert float(np.max(np.abs(arm.q() - q))) < REACHED_TOLERANCE_RAD
    backend.close()


@pytest.mark.parametrize("heard", [None, "no"])
def test_unclear_speech_or_no_while_moving_halts_like_stop(heard: str | None) -> None:
    """A "stop" misheard as "no", or rejected, must still stop a moving arm (it enters the stop state)."""
    s, backend, src = make(0.02)
    say(s, "begin", "take the red shoe")
    steps = record_steps(s, backend)
    t_heard = s.now_s() + 0.5
    src.add(HeardCommand(t_heard, cmd(heard) if heard else None, heard or "stob"))
    say(s, "yes")
    moving = [t for t, c in steps if np.any(c != 0.0)]
    assert moving and moving[0] < t_heard <= moving[-1] + 1e-9 < t_heard + 0.02
    assert s.state is State.STOP and s.robot.grasps == [] and s.fsm.holding is None
    consistent(s, backend)


def test_unclear_speech_between_motions_is_asked_again_not_a_stop() -> None:
    s, backend, src = make(0.02)
    say(s, "begin")
    state = s.state
    s.handle_command(None, heard="stob")
    assert s.state is state and s.speaker.history[-1].key == "repeat"

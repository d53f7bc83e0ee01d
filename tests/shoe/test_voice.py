"""Continuous listening in the assistant (issue 15 item 3), in simulated time: a synthesised "stop" stream
heard by the listener while the pick moves halts the arm within one control period of its recognition,
and ``shoe assist --voice --audio FILE.wav`` runs the same loop from the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from dressbot.cli.main import main
from dressbot.hri.audio import Audio, to_int16, write_wav
from dressbot.hri.listener import Listener, VadConfig
from dressbot.hri.tts import espeak_available, synthesize
from dressbot.sim.interfaces import GraspStatus
from dressbot.tasks.shoe.assist import ScriptRunner
from dressbot.tasks.shoe.backends import KinematicShoeBackend
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.dialogue import LiveCommands, StreamCommands
from dressbot.tasks.shoe.fsm import State
from dressbot.tasks.shoe.session import AssistantSession

pytestmark = pytest.mark.skipif(not espeak_available(), reason="espeak-ng is not installed")
RATE = 16000
#: the conversation: (stream time [s], sentence); "yes" after the read-back ends (~6.9 s), and "stop"
#: about 1.2 s into the pick that "yes" starts, before the gripper closes
CONVERSATION = [(0.3, "begin"), (2.5, "take the red shoe"), (7.0, "yes"), (9.0, "stop")]
STREAM_S = 11.0


@pytest.fixture(scope="module")
def recognizer():  # type: ignore[no-untyped-def]
    from dressbot.hri.speech import SpeechRecognizer

    return SpeechRecognizer()


def _stream() -> NDArray[np.float64]:
    """Room noise (RMS 30 LSB) with each sentence of the conversation at its time (default voice)."""
    rng = np.random.default_rng(0)
    y = rng.normal(0.0, 30.0, int(STREAM_S * RATE))
    for t0, text in CONVERSATION:
        x = synthesize(text).samples.astype(np.float64)
        k = int(t0 * RATE)
        y[k:k + len(x)] += x
    return y


@pytest.mark.parametrize("period_s", [0.01, 0.02])
def test_spoken_stop_heard_by_the_listener_halts_the_pick(recognizer, period_s: float) -> None:  # type: ignore[no-untyped-def]
    cfg = AssistConfig()
    backend = KinematicShoeBackend(cfg, control_period_s=period_s)
    session = AssistantSession(cfg, robot=backend.motion)
    runner = ScriptRunner(session, seed=0, recognizer=recognizer)
    source = StreamCommands(Listener(recognizer), _stream(), start_s=session.clock_s)
    session.commands = source
    arm = backend.robot.arm("arm")
    steps: list[tuple[float, NDArray[np.float64]]] = []  # (session time after a step, its velocity command)
    orig = backend.robot.step

    def step() -> None:
        c = arm.commanded_velocity()
        orig()
        steps.append((session.now_s(), c))

    backend.robot.step = step  # type: ignore[method-assign]
    while not source.finished:
        runner.pass_time(0.1)

    assert [h.command.tag if h.command else None for h in source.heard] == ["start", "red", "yes", "stop"]
    stop = source.heard[-1]
    # heard one hangover after the end of the word (the VAD closes the utterance then; simulated time)
    assert stop.time_s - stop.speech_end_s == pytest.approx(VadConfig().hangover_s, abs=0.011)
    yes_s = source.heard[2].time_s
    moving = [t for t, c in steps if np.any(c != 0.0)]
    assert moving and moving[0] < stop.time_s and any(t > yes_s for t in moving)
    # the last control period with a non-zero command ends within one period of the recognition
    assert stop.time_s - 1e-9 <= moving[-1] < stop.time_s + period_s
    assert len(session.log.stop_latencies_s) == 1 and -1e-9 <= session.log.stop_latencies_s[0] < period_s
    # end of the spoken word -> zero commanded velocity: the hangover plus at most one control period
    (e2e,) = session.log.speech_to_halt_s
    assert VadConfig().hangover_s - 1e-9 <= e2e < VadConfig().hangover_s + period_s + 1e-9
    np.testing.assert_array_equal(arm.commanded_velocity(), 0.0)
    np.testing.assert_array_equal(arm.qd(), 0.0)
    # the pick was interrupted before the grasp: nothing held, the red shoe still there
    assert session.state is State.STOP and session.fsm.holding is None and "red" in session.fsm.available
    assert session.robot.grasp_status() is not GraspStatus.HOLDING


def test_live_commands_from_a_thread_are_paced_and_timed(recognizer) -> None:  # type: ignore[no-untyped-def]
    """The microphone path with a recorded stream in place of the microphone: the listener thread's event
    arrives, its speech end precedes its poll, and the session clock is paced to the wall clock (a
    lower bound only: sleeping never takes less than asked)."""
    import time

    rng = np.random.default_rng(1)
    y = rng.normal(0.0, 30.0, int(1.6 * RATE))
    x = synthesize("stop").samples.astype(np.float64)
    y[int(0.2 * RATE):int(0.2 * RATE) + len(x)] += x
    blocks = [y[i:i + 1600] for i in range(0, len(y), 1600)]

    def read() -> NDArray[np.float64] | None:
        return blocks.pop(0) if blocks else None

    src = LiveCommands(Listener(recognizer), read)
    heard = []
    t = 5.0  # any session time: the first poll sets the origin
    heard += src.poll(t)
    w0 = time.perf_counter()
    while not src.finished and t < 65.0:
        t += 0.05
        heard += src.poll(t)
    assert time.perf_counter() - w0 >= t - 5.0 - 1e-3
    src.close()
    assert [h.command.tag if h.command else None for h in heard] == ["stop"]
    assert heard[0].speech_end_s <= heard[0].time_s


def test_assist_voice_from_a_recording(recognizer, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    wav = write_wav(tmp_path / "talk.wav", Audio(to_int16(_stream()), RATE))
    assert main(["shoe", "assist", "--voice", "--audio", str(wav), "--robot", "kinematic", "--json",
                 "--no-pictures"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [h["tag"] for h in out["heard"]] == ["start", "red", "yes", "stop"]
    assert out["state"] == "stop" and out["holding"] is None
    (e2e,) = out["speech_to_halt_s"]
    assert VadConfig().hangover_s - 1e-3 <= e2e < VadConfig().hangover_s + 0.01 + 1e-3  # 100 Hz control


def test_audio_needs_voice(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["shoe", "assist", "--audio", "x.wav", "--json"]) == 1
    assert "--audio: needs --voice" in capsys.readouterr().err


def test_microphone_stream_reads_raw_blocks_from_sox(tmp_path: Path) -> None:
    """The capture path with a WAV file as sox's input in place of the microphone device."""
    import shutil

    from dressbot.hri.audio import MicrophoneStream

    if shutil.which("sox") is None:
        pytest.skip("sox is not installed")
    x = to_int16(np.random.default_rng(2).normal(0.0, 3000.0, 16000 + 77))  # not a whole number of blocks
    wav = write_wav(tmp_path / "in.wav", Audio(x, RATE))
    mic = MicrophoneStream(block_s=0.02, source=[str(wav)])
    blocks = []
    while (b := mic.read_block()) is not None:
        blocks.append(b)
    mic.close()
    assert all(len(b) == 320 for b in blocks[:-1]) and len(blocks[-1]) == 77
    np.testing.assert_array_equal(np.concatenate(blocks), x)

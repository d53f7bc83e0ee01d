"""Continuous listening in simulated time: VAD segmentation, event end times, block-size independence."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from numpy.typing import NDArray

from dressbot.hri.listener import Listener, ListenEvent, VadConfig, frame_features, listen_in_thread
from dressbot.hri.tts import espeak_available, synthesize

needs_espeak = pytest.mark.skipif(not espeak_available(), reason="espeak-ng is not installed")
RATE = 16000
#: tolerance on the event's end time [s]: one 10 ms VAD frame, plus the word's decaying tail between
#: 1 % of its peak amplitude (our "end of word") and 9 dB above the noise floor (the VAD's threshold),
#: which for espeak-ng's final plosives and nasals is a few tens of ms
END_TOLERANCE_S = 0.05


@pytest.fixture(scope="module")
def recognizer():  # type: ignore[no-untyped-def]
    from dressbot.hri.speech import SpeechRecognizer

    return SpeechRecognizer()


def _word(text: str) -> tuple[NDArray[np.float64], float]:
    """Synthesised word and the time of its end within the clip [s] (last sample above 1 % of peak)."""
    x = synthesize(text).samples.astype(np.float64)
    loud = np.flatnonzero(np.abs(x) > 0.01 * np.abs(x).max())
    return x, (loud[-1] + 1) / RATE


def _stream(parts: list[tuple[float, str]], total_s: float, seed: int = 0) -> tuple[NDArray[np.float64], list[float]]:
    """Room noise (RMS 30 LSB) with each word starting at its time [s]; returns the stream and word end times."""
    rng = np.random.default_rng(seed)
    y = rng.normal(0.0, 30.0, int(total_s * RATE))
    ends = []
    for t0, text in parts:
        x, end = _word(text)
        k = int(t0 * RATE)
        y[k:k + len(x)] += x
        ends.append(t0 + end)
    return y, ends


def _feed_blocks(listener: Listener, y: NDArray[np.float64], block: int) -> list[ListenEvent]:
    events: list[ListenEvent] = []
    for i in range(0, len(y), block):
        listener.feed(y[i:i + block])
        events += listener.poll()
    return events + listener.flush()


def test_frame_features() -> None:
    t = np.arange(160) / RATE
    tone = 32767.0 * np.sin(2 * np.pi * 1000.0 * t + 0.3)
    e, z = frame_features(tone)
    assert e == pytest.approx(-3.01, abs=0.01)  # a full-scale sine over whole periods: mean square 1/2
    # the phase runs from 0.3 to 0.3 + 2 pi 1000 159 / 16000 = 62.74 rad: it crosses pi, 2 pi, ..., 19 pi
    assert z == pytest.approx(19 / 159)


@needs_espeak
def test_stop_at_a_known_time_gives_a_stop_event_with_its_end_time(recognizer) -> None:  # type: ignore[no-untyped-def]
    y, (end,) = _stream([(1.3, "stop")], 3.0)
    listener = Listener(recognizer)
    events = _feed_blocks(listener, y, 320)  # 20 ms blocks
    assert [e.tag for e in events] == ["stop"]
    ev = events[0]
    assert abs(ev.end_s - end) <= END_TOLERANCE_S, (ev.end_s, end)
    assert ev.start_s == pytest.approx(1.3, abs=0.1)
    # the VAD closes the utterance one hangover after the end of speech
    assert ev.detected_s - ev.end_s == pytest.approx(VadConfig().hangover_s, abs=0.011)


@needs_espeak
def test_two_commands_in_order_and_block_size_does_not_matter(recognizer) -> None:  # type: ignore[no-untyped-def]
    y, ends = _stream([(0.5, "take the red shoe"), (3.0, "stop")], 4.5, seed=1)
    a = _feed_blocks(Listener(recognizer), y, 160)
    b = _feed_blocks(Listener(recognizer), y, 4099)  # odd block size, not a multiple of a frame
    assert [e.tag for e in a] == ["red", "stop"]
    assert [(e.tag, e.start_s, e.end_s) for e in a] == [(e.tag, e.start_s, e.end_s) for e in b]
    for ev, end in zip(a, ends, strict=True):
        assert abs(ev.end_s - end) <= END_TOLERANCE_S


def test_noise_only_gives_no_event(recognizer) -> None:  # type: ignore[no-untyped-def]
    y = np.random.default_rng(3).normal(0.0, 30.0, 3 * RATE)
    listener = Listener(recognizer)
    assert _feed_blocks(listener, y, 800) == []
    assert listener.time_s == pytest.approx(3.0)


def test_bad_samples_are_refused(recognizer) -> None:  # type: ignore[no-untyped-def]
    from dressbot.core.errors import InputError

    with pytest.raises(InputError, match="NaN or Inf"):
        Listener(recognizer).feed(np.array([0.0, np.nan]))


@needs_espeak
def test_listening_thread_delivers_events(recognizer) -> None:  # type: ignore[no-untyped-def]
    y, _ = _stream([(0.4, "abort")], 1.5, seed=2)
    blocks = [y[i:i + 480] for i in range(0, len(y), 480)]
    got: list[ListenEvent] = []
    done = threading.Event()

    def read() -> NDArray[np.float64] | None:
        return blocks.pop(0) if blocks else None

    th = listen_in_thread(Listener(recognizer), read, got.append, done)
    th.join(timeout=30)
    assert not th.is_alive()
    assert [e.tag for e in got] == ["abort"]


class _CountingRecognizer:
    """Stands in for the recogniser: counts the utterances the VAD closed (no decoding)."""

    def __init__(self) -> None:
        self.durations_s: list[float] = []

    def recognize(self, audio):  # type: ignore[no-untyped-def]
        from dressbot.hri.speech import Recognition

        self.durations_s.append(audio.duration_s)
        return Recognition("", None, False, "no_speech", float("nan"), audio.duration_s)


@needs_espeak
@pytest.mark.parametrize("text", ["calibrate pointing", "take the yellow shoe", "abort", "yes", "move forward"])
def test_hangover_keeps_a_slow_sentence_in_one_utterance(text: str) -> None:
    # the slowest tuning speaker (en-us+f2, 140 words/min) has the longest pauses inside a sentence (up
    # to 70-80 ms, listener docstring); the default hangover must not cut any of these sentences in two
    x = synthesize(text, voice="en-us+f2", rate_wpm=140, pitch=60).samples.astype(np.float64)
    rng = np.random.default_rng(3)
    y = np.concatenate([rng.normal(0, 30, 8000), x + rng.normal(0, 30, len(x)), rng.normal(0, 30, 8000)])
    counting = _CountingRecognizer()
    _feed_blocks(Listener(counting), y, 160)  # type: ignore[arg-type]
    assert len(counting.durations_s) == 1


@needs_espeak
def test_a_hangover_shorter_than_the_pause_cuts_the_sentence() -> None:
    # the counter-check of the test above: the VAD does see the pause before the final "t" of "abort" as
    # non-speech, so a 50 ms hangover closes the utterance there (the "t" alone is too short to start
    # another one) and the audio handed over ends earlier than with the default hangover
    x = synthesize("abort", voice="en-us+f2", rate_wpm=140, pitch=60).samples.astype(np.float64)
    rng = np.random.default_rng(3)
    y = np.concatenate([rng.normal(0, 30, 8000), x + rng.normal(0, 30, len(x)), rng.normal(0, 30, 8000)])
    spans = []
    for hangover_s in (VadConfig().hangover_s, 0.050):
        counting = _CountingRecognizer()
        _feed_blocks(Listener(counting, config=VadConfig(hangover_s=hangover_s)), y, 160)  # type: ignore[arg-type]
        spans.append(counting.durations_s[0] - hangover_s)  # pre-roll + speech up to its last speech frame
    assert spans[1] < spans[0] - 0.05

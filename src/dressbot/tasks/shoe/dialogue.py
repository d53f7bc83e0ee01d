"""The read-back policy of the shoe assistant and the commands heard while the robot moves (issue 15).

*Read-back.* The decision module (:mod:`dressbot.tasks.shoe.fsm`) reads back every command that would
pick a shoe, move towards the person or release the shoe, and executes it only on "yes" (or "that's
ok"). A user's :class:`ConfirmationPolicy`, stored in their profile (namespace :data:`NAMESPACE`), may
skip the question for commands the recogniser reports with a confidence above the user's threshold --
and never below the recogniser's own ROC-based floor, ``hri.speech.SKIP_CONFIRMATION_MIN_CONFIDENCE``,
when the recogniser states one; the default policy never skips. "stop" and "abort" are never read back.

*Commands during a motion.* A :class:`CommandSource` is polled by the session once per control period
while the robot moves (and whenever the session is called): :class:`ScriptedCommands` replays commands at
stated times of the session's simulated clock (tests, ``after SECONDS TEXT`` lines of an assist script),
:class:`QueuedCommands` takes commands from any thread (the viewer). Continuous listening (``dressbot shoe
assist --voice``): :class:`StreamCommands` runs a :class:`dressbot.hri.listener.Listener` on a recorded
stream that plays on the session clock (simulated time: tests, ``--voice --audio FILE.wav``);
:class:`LiveCommands` runs it in a thread on a live stream (the microphone) and paces the session's
simulated clock to the wall clock, so that the person talks to a robot that moves in real time.
"""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.hri.grammar import Command, parse_text
from dressbot.usermodel.store import ProfileStore

if TYPE_CHECKING:
    from dressbot.hri.listener import Listener, ListenEvent

#: profile namespace of the policy (its own, so the shoe profile's schema does not change)
NAMESPACE = "shoe_dialogue"
SCHEMA_VERSION = 1


def _recogniser_threshold() -> float | None:
    """The recogniser's own recommendation (``hri.speech.SKIP_CONFIRMATION_MIN_CONFIDENCE``), if it has one."""
    from dressbot.hri import speech

    v = getattr(speech, "SKIP_CONFIRMATION_MIN_CONFIDENCE", None)
    return float(v) if v is not None else None


@dataclass(frozen=True)
class ConfirmationPolicy:
    """When a confirmable command may run without being read back.

    Attributes:
        skip_above_confidence: skip the read-back for commands recognised with a confidence strictly
            above this (0-1) and at least the recogniser's floor (if it states one); None (the default):
            always read back. Typed commands carry no confidence and are always read back.
    """

    skip_above_confidence: float | None = None

    def __post_init__(self) -> None:
        v = self.skip_above_confidence
        number = isinstance(v, int | float) and not isinstance(v, bool)
        if v is not None and not (number and math.isfinite(v) and 0.0 <= v <= 1.0):
            raise InputError(f"skip_above_confidence: expected a number from 0 to 1 or null, got {v!r}")

    def skips(self, confidence: float | None) -> bool:
        """True if a command recognised with ``confidence`` runs without the read-back."""
        t = self.skip_above_confidence
        if t is None or confidence is None or not math.isfinite(confidence) or not confidence > t:
            return False
        floor = _recogniser_threshold()  # what the recogniser's ROC justifies, for every user
        return floor is None or confidence >= floor

    @classmethod
    def recommended(cls) -> ConfirmationPolicy:
        """Skipping above the recogniser's recommended confidence; raises if it recommends none."""
        t = _recogniser_threshold()
        if t is None:
            raise InputError("the speech recogniser recommends no confidence for skipping the read-back",
                             hint="give the threshold explicitly")
        return cls(t)


def load_policy(store: ProfileStore, user: str) -> ConfirmationPolicy:
    """The user's stored policy (the default when none is stored).

    Raises:
        InputError: the stored field is not a number from 0 to 1 or null (names the store and field).
        NewerSchemaError: written by a newer dressbot.
    """
    got = store.load_or_default(user, NAMESPACE, {"skip_above_confidence": None}, SCHEMA_VERSION)
    try:
        return ConfirmationPolicy(got.payload.get("skip_above_confidence"))
    except InputError as exc:
        raise InputError(f"{store.path}: profile {user!r}/{NAMESPACE!r}: {exc}") from None


def save_policy(store: ProfileStore, user: str, policy: ConfirmationPolicy) -> None:
    """Store the user's policy (one field, merged in one transaction)."""
    store.merge(user, NAMESPACE, {"skip_above_confidence": policy.skip_above_confidence}, SCHEMA_VERSION)


@dataclass(frozen=True)
class HeardCommand:
    """A recognised utterance: when it was heard on the session clock [s] (the recognition's time), the
    command (None: rejected), what was heard, the recogniser's confidence (None: unknown, e.g. typed) and
    when the speech ended on the session clock [s] (NaN: unknown; a listener's events know it)."""

    time_s: float
    command: Command | None
    heard: str = ""
    confidence: float | None = None
    speech_end_s: float = float("nan")


class CommandSource(Protocol):
    """Commands that arrive while the session runs."""

    def poll(self, now_s: float) -> list[HeardCommand]:
        """The commands heard up to session time ``now_s`` and not yet returned, oldest first."""
        ...


class ScriptedCommands:
    """Commands at stated times of the session clock (simulated time)."""

    def __init__(self, commands: Iterable[HeardCommand] = ()) -> None:
        self._items: list[HeardCommand] = sorted(commands, key=lambda c: c.time_s)

    def add(self, item: HeardCommand) -> None:
        """Schedule one more command."""
        self._items.append(item)
        self._items.sort(key=lambda c: c.time_s)

    def poll(self, now_s: float) -> list[HeardCommand]:
        n = 0
        while n < len(self._items) and self._items[n].time_s <= now_s + 1e-9:
            n += 1
        due, self._items = self._items[:n], self._items[n:]
        return due

    def __len__(self) -> int:
        return len(self._items)


class QueuedCommands:
    """Commands put from any thread (a listener's callback); each is due as soon as it is put."""

    def __init__(self) -> None:
        self._q: queue.SimpleQueue[HeardCommand] = queue.SimpleQueue()

    def put(self, command: Command | None, heard: str = "", confidence: float | None = None) -> None:
        """Queue a recognised command (thread-safe); it is stamped with the session time it is polled at."""
        self._q.put(HeardCommand(float("nan"), command, heard, confidence))

    def poll(self, now_s: float) -> list[HeardCommand]:
        out: list[HeardCommand] = []
        while True:
            try:
                c = self._q.get_nowait()
            except queue.Empty:
                return out
            out.append(HeardCommand(now_s, c.command, c.heard, c.confidence))


def heard_from_event(ev: ListenEvent, time_s: float, speech_end_s: float) -> HeardCommand | None:
    """The session's view of a listener event (None for a VAD trigger without speech, e.g. a knock: the
    recogniser's ``no_speech``; a rejected utterance is a ``None`` command, answered "please repeat")."""
    rec = ev.recognition
    if rec.reason == "no_speech":
        return None
    return HeardCommand(time_s, parse_text(rec.text) if rec.accepted else None, rec.text, rec.confidence,
                        speech_end_s)


class StreamCommands:
    """What a continuous listener hears in a recorded stream that plays on the session clock.

    Stream time 0 is session time ``start_s``. At every ``poll(now_s)`` the listener is fed the stream up
    to ``now_s`` (once per control period during a motion), so an utterance is recognised at the session
    time its end-pointing closes it (the end of speech plus the VAD's hangover), in simulated time: the
    recogniser's computing time is wall-clock time and is not added (``benchmarks/bench_speech.py``
    measures it). Everything heard is kept in :attr:`heard`.

    Args:
        listener: the listener (VAD + recogniser).
        samples: the stream at the listener's rate (int16-scaled).
        start_s: session time of the stream's first sample [s].
    """

    def __init__(self, listener: Listener, samples: NDArray[np.generic], start_s: float = 0.0) -> None:
        self.listener = listener
        self._x = np.asarray(samples, dtype=np.float64).reshape(-1)
        self.start_s = float(start_s)
        self._fed = 0
        self._flushed = False
        self.heard: list[HeardCommand] = []
        self.events: list[ListenEvent] = []

    @property
    def end_s(self) -> float:
        """Session time of the stream's end [s]."""
        return self.start_s + len(self._x) / self.listener.rate_hz

    @property
    def finished(self) -> bool:
        """True once the whole stream was heard."""
        return self._flushed

    def poll(self, now_s: float) -> list[HeardCommand]:
        k = int(math.floor((now_s - self.start_s) * self.listener.rate_hz + 1e-6))
        k = min(len(self._x), max(self._fed, k))
        events = self.listener.feed(self._x[self._fed:k]) if k > self._fed else []
        self._fed = k
        if k == len(self._x) and not self._flushed:
            events += self.listener.flush()
            self._flushed = True
        self.listener.poll()  # the events are returned here; do not let the listener's queue grow
        out = []
        for ev in events:
            self.events.append(ev)
            hc = heard_from_event(ev, self.start_s + ev.detected_s, self.start_s + ev.end_s)
            if hc is not None:
                out.append(hc)
        self.heard += out
        return out


class LiveCommands:
    """What a listener thread hears on a live stream (the microphone), for a session in real time.

    A daemon thread reads blocks with ``read_block`` (None: the stream ended) and runs the listener on
    them (:func:`dressbot.hri.listener.listen_in_thread`). ``poll(now_s)`` first waits until the wall
    clock has caught up with the session clock (with ``pace``; the simulated robot runs faster than real
    time, and a person must be able to say "stop" while it moves), then returns the utterances recognised
    since the last poll, stamped ``now_s``. Their ``speech_end_s`` is the session time of the end of
    speech: ``now_s`` minus the wall-clock time since then, where the stream's wall-clock origin is the
    earliest ``read time - samples read / rate`` over the blocks read (a block cannot arrive before it
    was captured; buffering inside the capture device is not seen).

    Args:
        listener: the listener (VAD + recogniser); used from the thread only.
        read_block: blocking reader of the next block, e.g. :meth:`dressbot.hri.audio.MicrophoneStream.read_block`.
        pace: pace the session clock to the wall clock.
    """

    def __init__(self, listener: Listener, read_block: Callable[[], NDArray[np.generic] | None],
                 pace: bool = True) -> None:
        from dressbot.hri.listener import listen_in_thread

        self.listener = listener
        self.pace = pace
        self._clock = time.perf_counter
        self._q: queue.SimpleQueue[ListenEvent] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._samples = 0
        self.stream_t0_wall_s = math.inf
        self._origin: tuple[float, float] | None = None  # (session time, wall time) of the first poll
        self.heard: list[HeardCommand] = []

        def read() -> NDArray[np.generic] | None:
            block = read_block()
            if block is not None:
                self._samples += len(block)
                self.stream_t0_wall_s = min(self.stream_t0_wall_s,
                                            self._clock() - self._samples / self.listener.rate_hz)
            return block

        self._thread = listen_in_thread(listener, read, self._q.put, self._stop)

    @property
    def finished(self) -> bool:
        """True once the stream ended and everything heard was returned."""
        return not self._thread.is_alive() and self._q.empty()

    def session_time(self, wall_s: float) -> float:
        """The session time of a wall-clock time (after the first poll; NaN before)."""
        if self._origin is None:
            return float("nan")
        return self._origin[0] + (wall_s - self._origin[1])

    def poll(self, now_s: float) -> list[HeardCommand]:
        if self._origin is None:
            self._origin = (now_s, self._clock())
        elif self.pace:
            wait = self._origin[1] + (now_s - self._origin[0]) - self._clock()
            if wait > 0.0:
                time.sleep(wait)
        out = []
        while True:
            try:
                ev = self._q.get_nowait()
            except queue.Empty:
                break
            since_end_s = self._clock() - (self.stream_t0_wall_s + ev.end_s)
            hc = heard_from_event(ev, now_s, now_s - since_end_s)
            if hc is not None:
                out.append(hc)
        self.heard += out
        return out

    def close(self, timeout_s: float = 1.0) -> None:
        """Stop listening (the thread ends after its current block)."""
        self._stop.set()
        self._thread.join(timeout_s)

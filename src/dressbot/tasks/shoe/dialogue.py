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
:class:`QueuedCommands` takes commands from any thread (a continuous listener, the viewer).
"""

from __future__ import annotations

import math
import queue
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

from dressbot.core.errors import InputError
from dressbot.hri.grammar import Command
from dressbot.usermodel.store import ProfileStore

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
    """A recognised utterance: when it ended on the session clock [s], the command (None: rejected), what
    was heard, and the recogniser's confidence (None: unknown, e.g. typed)."""

    time_s: float
    command: Command | None
    heard: str = ""
    confidence: float | None = None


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

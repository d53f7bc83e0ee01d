"""The read-back policy (stored per user) and the command sources of the shoe assistant (issue 15)."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from dressbot.core.errors import InputError
from dressbot.hri.grammar import command_for_tag
from dressbot.tasks.shoe.dialogue import (
    NAMESPACE,
    SCHEMA_VERSION,
    ConfirmationPolicy,
    HeardCommand,
    QueuedCommands,
    ScriptedCommands,
    load_policy,
    save_policy,
)
from dressbot.usermodel.store import ProfileStore


@pytest.mark.parametrize(("threshold", "confidence", "skips"), [
    (None, 0.999, False),  # the default: always read back
    (0.8, None, False),  # typed: no confidence
    (0.8, 0.8, False),  # strictly above
    (0.8, 0.999, True),
    (0.8, float("nan"), False),
    (0.9995, 0.999, False),
])
def test_policy_skips_only_above_its_confidence(monkeypatch: pytest.MonkeyPatch, threshold: float | None,
                                                confidence: float | None, skips: bool) -> None:
    from dressbot.hri import speech

    # the policy's own threshold, with no recogniser floor (the floor is tested below)
    monkeypatch.setattr(speech, "SKIP_CONFIRMATION_MIN_CONFIDENCE", None, raising=False)
    assert ConfirmationPolicy(threshold).skips(confidence) is skips


def test_the_shipped_recogniser_floor_allows_no_skipping() -> None:
    from dressbot.hri import speech

    # docs/shoe.md: the ROC justifies skipping at no confidence level, so the floor is 1.0
    assert speech.SKIP_CONFIRMATION_MIN_CONFIDENCE == 1.0
    assert not ConfirmationPolicy(0.5).skips(0.999)


@pytest.mark.parametrize("floor", [None, 0.97])
def test_policy_never_skips_below_the_recognisers_floor(monkeypatch: pytest.MonkeyPatch, floor: float | None) -> None:
    from dressbot.hri import speech

    monkeypatch.setattr(speech, "SKIP_CONFIRMATION_MIN_CONFIDENCE", floor, raising=False)
    policy = ConfirmationPolicy(0.5)
    assert policy.skips(0.9) is (floor is None)
    assert policy.skips(0.98)
    if floor is None:
        with pytest.raises(InputError, match="recommends no confidence"):
            ConfirmationPolicy.recommended()
    else:
        assert ConfirmationPolicy.recommended() == ConfirmationPolicy(floor)


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), float("inf"), True, "0.9"])
def test_policy_rejects_a_threshold_outside_zero_to_one(bad: object) -> None:
    with pytest.raises(InputError, match="skip_above_confidence"):
        ConfirmationPolicy(bad)  # type: ignore[arg-type]


def test_policy_is_stored_per_user(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.db")
    assert load_policy(store, "ana") == ConfirmationPolicy()
    save_policy(store, "ana", ConfirmationPolicy(0.9))
    assert load_policy(store, "ana") == ConfirmationPolicy(0.9)
    assert load_policy(store, "bob") == ConfirmationPolicy()
    save_policy(store, "ana", ConfirmationPolicy(None))
    assert load_policy(store, "ana") == ConfirmationPolicy()


def test_a_bad_stored_policy_is_one_error_naming_store_and_field(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.db")
    store.write("ana", NAMESPACE, {"skip_above_confidence": 7}, SCHEMA_VERSION)
    with pytest.raises(InputError, match=r"p\.db: profile 'ana'/'shoe_dialogue': skip_above_confidence"):
        load_policy(store, "ana")


def test_scripted_commands_come_when_due_in_time_order() -> None:
    stop, yes = command_for_tag("stop"), command_for_tag("yes")
    src = ScriptedCommands([HeardCommand(2.0, stop), HeardCommand(1.0, yes)])
    assert src.poll(0.5) == []
    assert [c.command for c in src.poll(1.0)] == [yes]
    src.add(HeardCommand(1.5, None, "mumble"))
    assert [c.heard for c in src.poll(5.0)] == ["mumble", ""] and len(src) == 0


def test_queued_commands_from_another_thread_are_stamped_when_polled() -> None:
    src = QueuedCommands()
    t = threading.Thread(target=src.put, args=(command_for_tag("stop"), "stop", 0.7))
    t.start()
    t.join()
    got = src.poll(3.25)
    assert got == [HeardCommand(3.25, command_for_tag("stop"), "stop", 0.7)] and src.poll(4.0) == []

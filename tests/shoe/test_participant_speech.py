"""What simulated participants say (issue 15 item 6): near misses, out-of-grammar remarks, repetitions,
the experimenter's re-prompt, and the false-accept counters."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from dressbot.tasks.shoe import participants as P
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.participants import NEAR_MISS_OF, Participant, ParticipantModel, SimulatedUser


@dataclass
class _Log:
    rejected_inputs: int = 0
    events: list[Any] = field(default_factory=list)
    confirmations_asked: int = 0


class _Session:
    """Just enough of AssistantSession: a clock, a log, and what it heard."""

    def __init__(self, confirm: bool = False) -> None:
        self.clock_s = 0.0
        self.log = _Log()
        self.heard: list[tuple[str, str | None]] = []
        self.confirm = confirm

    def advance(self, dt_s: float) -> None:
        self.clock_s += dt_s

    def on_skeleton(self, frame: Any) -> None:
        return None

    def handle_command(self, cmd: Any, heard: str = "") -> None:
        self.heard.append((heard, cmd.tag if cmd is not None else None))
        if cmd is None:
            self.log.rejected_inputs += 1
        elif self.confirm:
            self.log.confirmations_asked += 1


#: (text, level) -> what a further attempt's new rendition is recognised as (default: rejected)
FRESH: dict[tuple[str, int], tuple[str | None, float]] = {}
#: the further attempts rendered: (text, level, k)
FRESH_CALLS: list[tuple[str, int, int]] = []


@pytest.fixture(autouse=True)
def _fresh_renditions(monkeypatch: pytest.MonkeyPatch) -> None:
    """Further attempts at a level are new renditions (``repeat_rendition``); here without espeak-ng."""
    FRESH.clear()
    FRESH_CALLS.clear()

    def fake(p: Participant, text: str, level: int, k: int) -> tuple[str | None, float]:
        FRESH_CALLS.append((text, level, k))
        return FRESH.get((text, level), (None, 0.5))

    monkeypatch.setattr(P, "repeat_rendition", fake)


def _user(bank: dict[str, Any], **rates: float) -> SimulatedUser:
    p = Participant(pid=5, group=1, order=("speech", "pointing"), voice="en-us", rate_wpm=160, pitch=50,
                    snr_db=30.0, bias_rad=0.0, gain=1.0, scatter_rad=0.0, preferred_dxy_m=0.4,
                    preferred_dz_m=0.5, placement_sd_m=0.01, reaction_median_s=0.8, seed=0)
    model = ParticipantModel(**{"near_miss_rate": 0.0, "out_of_grammar_rate": 0.0, "repetition_rate": 0.0,
                                **rates})
    return SimulatedUser(p, bank, AssistConfig(), np.random.default_rng(0), model=model)


def test_stuck_participant_gets_the_experimenters_reprompt() -> None:
    # "begin" is never recognised at the two ordinary effort levels, only after the re-prompt
    bank = {"begin": [[(None, 0.5)], [(None, 0.6)], [("start", 0.7)]]}
    user = _user(bank)
    s = _Session()
    for _ in range(5):
        user.say(s, "begin")
    assert [t for _, t in s.heard] == [None, None, None, None, "start"]
    assert user.stats.reprompts == 1
    # the bank's version at each level once, then new renditions: the 2nd and 3rd attempt at level 1
    assert FRESH_CALLS == [("begin", 1, 1), ("begin", 1, 2)]
    # the re-prompt (3 s) happened once, before the fifth attempt
    user.say(s, "begin")
    assert user.stats.reprompts == 1


def test_no_reprompt_without_four_rejections_in_a_row() -> None:
    bank = {"begin": [[(None, 0.5)], [("start", 0.6)], [("start", 0.7)]]}
    user = _user(bank)
    s = _Session()
    for _ in range(3):
        user.say(s, "begin")
    assert [t for _, t in s.heard] == [None, "start", None]  # after an accept, back to the first level
    assert user.stats.reprompts == 0


def test_a_command_taken_for_another_one_counts_as_not_understood() -> None:
    # en-gb-scotland in the studies: "that's ok" rejected in the ordinary voice and taken for "stop" when
    # said louder and slower; the participant keeps escalating and gets the re-prompt (before: the wrong
    # accept reset the escalation, and the trial cycled between the two levels until its budget)
    bank = {"that's ok": [[(None, 0.5)], [("stop", 0.6)], [("ok", 0.7)]]}
    FRESH[("that's ok", 1)] = ("stop", 0.6)
    user = _user(bank)
    s = _Session()
    for _ in range(5):
        user.say(s, "that's ok")
    assert [t for _, t in s.heard] == [None, "stop", "stop", "stop", "ok"]
    assert user.stats.reprompts == 1 and user.stats.wrong_command_accepts == 3


def test_near_miss_false_accept_is_counted_and_the_command_follows() -> None:
    nm = NEAR_MISS_OF["dress me"]
    bank = {"dress me": [[("dress", 0.5)], [("dress", 0.5)]], nm: [[("dress", 0.6)]]}
    user = _user(bank, near_miss_rate=1.0)
    s = _Session(confirm=True)
    user.say(s, "dress me")
    assert s.heard == [(nm, "dress"), ("dress me", "dress")]
    assert user.stats.near_misses == 1 and user.stats.false_accepts == 1
    assert user.stats.false_accept_confirmations == 1
    assert user.stats.utterances == 2


def test_rejected_out_of_grammar_remark_is_not_a_false_accept() -> None:
    from dressbot.tasks.shoe.participants import OUT_OF_GRAMMAR

    bank: dict[str, Any] = {"stop": [[("stop", 0.3)], [("stop", 0.3)]]}
    bank.update({t: [[(None, 0.6)]] for t in OUT_OF_GRAMMAR})
    user = _user(bank, out_of_grammar_rate=1.0)
    s = _Session()
    user.say(s, "stop")
    assert s.heard[0][0] in OUT_OF_GRAMMAR and s.heard[0][1] is None and s.heard[1] == ("stop", "stop")
    assert user.stats.out_of_grammar == 1 and user.stats.false_accepts == 0
    assert user.stats.false_accept_confirmations is None  # no confirmation happened: nothing to count


def test_repetition_says_the_command_twice_and_counts_a_wrong_command() -> None:
    bank = {"move back": [[("up", 0.5)], [("up", 0.5)]]}
    user = _user(bank, repetition_rate=1.0)
    s = _Session()
    user.say(s, "move back")
    assert s.heard == [("move back", "up"), ("move back", "up")]
    assert user.stats.repetitions == 1 and user.stats.wrong_command_accepts == 2


def test_re_prompted_renditions_are_made_once_per_process(monkeypatch) -> None:
    """The re-prompted effort's renditions come from the participant's own stream, so every trial that
    reaches it replays the first rendering: render runs once per (participant, text, level, count)."""
    import dressbot.hri.speech as speech
    from dressbot.tasks.shoe import participants as P

    calls: list[tuple[str, int, int]] = []

    def fake_render(p, text, level, n, rng, recognizer):
        calls.append((text, level, n))
        return [("start", float(rng.uniform(0.5, 1.0))) for _ in range(n)]

    monkeypatch.setattr(P, "render", fake_render)
    monkeypatch.setattr(speech, "shared_recognizer", lambda: None)
    monkeypatch.setattr(P, "_REPROMPTED", {})
    p = _user({}).p
    first = P.reprompt_renditions(p, "begin", 2, 1)
    again = P.reprompt_renditions(p, "begin", 2, 1)
    assert again == first and again is not first  # a copy: the trial's bank may grow it
    assert calls == [("begin", 2, 1)]
    P.reprompt_renditions(p, "begin", 2, 2)  # another count, another text: rendered
    P.reprompt_renditions(p, "dress me", 2, 1)
    assert calls == [("begin", 2, 1), ("begin", 2, 2), ("dress me", 2, 1)]


def test_repeats_are_new_renditions_and_the_experimenter_asks_for_the_ordinary_voice_again() -> None:
    # seed 1000's P10 (en-gb-x-gbcwmd+f4, sixth session): "take this shoe" is recognised in 5 of 8 new
    # renditions in the ordinary voice and in 0 of 8 louder or re-prompted ones; the bank's one ordinary
    # version happened to be rejected. Replaying it (before) failed every attempt until the budget ran
    # out; now the louder and re-prompted attempts fail, the experimenter asks for the ordinary voice
    # again after 8 failures, and a new ordinary rendition gets through
    bank = {"take this shoe": [[(None, 1.1)], [(None, 1.3)], [(None, 1.5)]]}
    FRESH[("take this shoe", 0)] = ("take", 1.1)
    user = _user(bank)
    s = _Session()
    for _ in range(9):
        user.say(s, "take this shoe")
    assert [t for _, t in s.heard] == [None] * 8 + ["take"]
    assert user.stats.reprompts == 2
    assert FRESH_CALLS == [("take this shoe", 1, 1), ("take this shoe", 1, 2), ("take this shoe", 2, 1),
                           ("take this shoe", 2, 2), ("take this shoe", 2, 3), ("take this shoe", 0, 1)]
    user.say(s, "take this shoe")  # understood: the next request starts from the bank's ordinary version
    assert FRESH_CALLS[-1] == ("take this shoe", 0, 1) and s.heard[-1] == ("take this shoe", None)


def test_repeat_renditions_come_from_their_own_stream_once_per_process(monkeypatch: pytest.MonkeyPatch) -> None:
    import dressbot.hri.speech as speech

    monkeypatch.undo()  # the real repeat_rendition, with render faked
    calls: list[tuple[str, int, int]] = []

    def fake_render(p, text, level, n, rng, recognizer):  # type: ignore[no-untyped-def]
        calls.append((text, level, n))
        return [("take", float(rng.uniform(0.5, 1.0))) for _ in range(n)]

    monkeypatch.setattr(P, "render", fake_render)
    monkeypatch.setattr(speech, "shared_recognizer", lambda: None)
    monkeypatch.setattr(P, "_REPEATED", {})
    p = _user({}).p
    a1, a1_again, a2 = (P.repeat_rendition(p, "take this shoe", 1, k) for k in (1, 1, 2))
    assert a1 == a1_again and a1 != a2  # the same attempt replays; another attempt is another rendition
    assert calls == [("take this shoe", 1, 1), ("take this shoe", 1, 1)]

"""Test 4 of the recogniser: MFCC features, DTW, and how the template match revises the decoder."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dressbot.hri.audio import Audio
from dressbot.hri.speech import Recognition, RecognizerConfig, combine
from dressbot.hri.templates import TemplateMatch, dtw_distances, features
from dressbot.hri.tts import espeak_available


def test_dtw_is_zero_on_itself_finite_on_a_stretch_and_inf_when_unreachable() -> None:
    rng = np.random.default_rng(0)
    q = rng.normal(size=(20, 3))
    stretched = np.repeat(q, 2, axis=0)[:39]  # the template twice as slow: reachable with (1, 2) steps
    too_long = np.repeat(q, 3, axis=0)  # three times: the utterance cannot cover it
    k = np.zeros((3, 60, 3))
    k[0, :20], k[1, :39], k[2, :60] = q, stretched, too_long
    d = dtw_distances(q, k, np.array([20, 39, 60]))
    # float32 costs by |q|^2 + |t|^2 - 2 q.t: a zero distance comes out as the square root of the
    # rounding error, sqrt(6e-8 x 2 |q|^2) ~ 6e-4 per frame at |q|^2 ~ 3
    assert d[0] == pytest.approx(0.0, abs=1e-3)
    assert d[1] == pytest.approx(0.0, abs=1e-3)  # every other template frame skipped: the same frames
    assert math.isinf(d[2])
    other = dtw_distances(rng.normal(size=(20, 3)), k[:1], np.array([20]))
    assert other[0] > 0.5


def test_features_keep_only_the_speech_span_and_are_normalised() -> None:
    rng = np.random.default_rng(1)
    x = np.zeros(16000)
    x[6000:10000] = rng.normal(0.0, 3000.0, 4000)  # 0.25 s of "speech" in 1 s of silence
    f = features(Audio(x.astype(np.int16), 16000))
    assert f.shape[1] == 24
    # 25 frames of 10 ms (+3 padding each side, +window overlap), averaged in pairs
    assert 12 <= f.shape[0] <= 19
    np.testing.assert_allclose(f.mean(axis=0), 0.0, atol=1e-9)


def _match(**d: float) -> TemplateMatch:
    sentences = {"move up": 5.0, "move back": 5.0, "stop": 5.0, "take the red shoe": 5.0}
    sentences.update({k.replace("_", " "): v for k, v in d.items()})
    return TemplateMatch(tuple(sorted(sentences.items(), key=lambda kv: kv[1])))


CFG = RecognizerConfig(template_veto_margin=0.1, template_min_margin=0.2, template_max_excess=0.0,
                       template_switch_margin=0.3, motion_guard=False)  # test 4 alone; test 5 below


def _rec(text: str, accepted: bool, reason: str, excess: float = -1.0, conf: float = 0.9) -> Recognition:
    from dressbot.hri.grammar import UTTERANCES

    return Recognition(text, UTTERANCES.get(text) if accepted else None, accepted, reason, math.nan, 1.0,
                       confidence=conf, gap_excess_nats_per_frame=excess)


def test_combine_vetoes_a_decoder_accept_the_templates_contradict() -> None:
    first = _rec("move up", True, "ok")
    kept = combine(first, _match(move_up=1.0, move_back=1.05), CFG)  # margin -0.05 >= -0.1: kept
    assert kept.accepted and kept.tag == "up" and kept.confidence >= 0.5
    vetoed = combine(first, _match(move_up=1.2, move_back=1.0), CFG)  # margin -0.2
    assert not vetoed.accepted and vetoed.reason == "template_disagrees" and vetoed.confidence < 0.5
    assert vetoed.decoder_reason == "ok" and vetoed.template_sentence == "move back"


def test_combine_rescues_an_ambiguous_path_the_templates_confirm() -> None:
    first = _rec("move back", False, "ambiguous", excess=-0.5, conf=0.2)
    ok = combine(first, _match(move_back=1.0, move_up=1.3), CFG)
    assert ok.accepted and ok.tag == "back" and ok.confidence >= 0.5
    weak = combine(first, _match(move_back=1.0, move_up=1.1), CFG)  # margin 0.1 < 0.2
    assert not weak.accepted
    # a path that failed the gap test by more than the allowed excess stays rejected
    far = combine(_rec("move back", False, "out_of_grammar", excess=0.4, conf=0.3), _match(move_back=1.0), CFG)
    assert not far.accepted and far.reason == "out_of_grammar"


def test_combine_switches_to_the_template_sentence_only_if_its_forced_path_passes() -> None:
    first = _rec("move up", False, "ambiguous", excess=-0.5, conf=0.2)
    asked: list[str] = []

    def align(passes: bool):  # type: ignore[no-untyped-def]
        def f(sentence: str) -> Recognition:
            asked.append(sentence)
            return _rec(sentence, passes, "ok" if passes else "out_of_grammar", excess=-0.3 if passes else 0.2)
        return f

    m = _match(move_back=1.0, move_up=1.5)
    sw = combine(first, m, CFG, align=align(True))
    assert sw.accepted and sw.tag == "back" and sw.text == "move back" and asked == ["move back"]
    assert not combine(first, m, CFG, align=align(False)).accepted
    assert not combine(first, m, CFG).accepted  # no forced path: never switch
    # a partial path is completed the same way; a switch needs the template margin
    part = _rec("take the", False, "partial")
    assert combine(part, _match(take_the_red_shoe=1.0), CFG, align=align(True)).tag == "red"
    assert not combine(part, _match(take_the_red_shoe=4.9), CFG, align=align(True)).accepted
    # a command the decoder accepted is never switched to another one
    acc = combine(_rec("stop", True, "ok"), _match(stop=1.0, move_back=0.95), CFG, align=align(True))
    assert acc.accepted and acc.tag == "stop"


def test_no_motion_swap_guard_rejects_a_motion_command_another_one_competes_with() -> None:
    guard = replace(CFG, motion_guard=True, motion_nbest_margin=0.07, motion_template_margin=0.1)

    def align(sentence: str) -> Recognition:
        return _rec(sentence, True, "ok", excess=-0.3)

    # the held-out case of the third session: the decoder's path "move back" (ambiguous), the templates
    # prefer "move down" by 0.3: test 4 alone switches to "down"; test 5 asks again
    first = _rec("move back", False, "ambiguous", excess=-0.5, conf=0.2)
    m = _match(move_down=1.0, move_back=1.3)
    assert combine(first, m, CFG, align=align).tag == "down"
    r = combine(first, m, guard, align=align)
    assert not r.accepted and r.reason == "motion_conflict" and r.confidence < 0.5
    # a partial path naming another direction also competes; one naming none does not
    blue = _match(take_the_blue_shoe=1.0)
    assert combine(_rec("take the red", False, "partial"), blue, guard, align=align).reason == "motion_conflict"
    assert combine(_rec("take the", False, "partial"), blue, guard, align=align).tag == "blue"
    # an accepted command whose N-best list has another motion command within the margin
    up = replace(_rec("move up", True, "ok"), nbest=(("move up", -10.0), ("move down", -10.05)))
    assert combine(up, _match(move_up=1.0), guard).reason == "motion_conflict"
    far = replace(up, nbest=(("move up", -10.0), ("move down", -10.2)))
    assert combine(far, _match(move_up=1.0), guard).tag == "up"
    # ... or a template sentence of another motion command within the template margin
    assert combine(_rec("move up", True, "ok"), _match(move_up=1.0, move_back=1.05), guard).reason == "motion_conflict"
    # "stop" is not a motion: never held back by the guard
    st = replace(_rec("stop", True, "ok"), nbest=(("stop", -10.0), ("move up", -10.01)))
    assert combine(st, _match(stop=1.0, move_up=1.01), guard).tag == "stop"


@pytest.mark.skipif(not espeak_available(), reason="espeak-ng is not installed")
@pytest.mark.parametrize("sentence", ["take the red shoe", "move back", "stop"])
def test_noise_floor_brings_a_noisy_utterance_closer_to_its_clean_self(
        sentence: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import dressbot.hri.templates as tm
    from dressbot.hri.audio import add_noise
    from dressbot.hri.tts import synthesize

    clean = synthesize(sentence)
    noisy = add_noise(clean, 15.0, np.random.default_rng(2))

    def dist(floor_db: float | None) -> float:
        monkeypatch.setattr(tm, "NOISE_FLOOR_DB", floor_db)
        c, n = features(clean), features(noisy)
        k = np.zeros((1, max(c.shape[0], n.shape[0]), c.shape[1]))
        k[0, :c.shape[0]] = c
        return float(dtw_distances(n, k, np.array([c.shape[0]]))[0])

    # measured (espeak-ng 1.51, en-us): 0.58, 0.82, 0.77 of the distance without the floor
    assert dist(9.0) < 0.9 * dist(None)


def test_motion_tie_guard_needs_the_switch_margin_to_settle_a_decoder_tie_between_motions() -> None:
    # sixth session: the decoder's "move back" ties with "move up" (test 3: ambiguous); the templates'
    # own preference for "move back" (margin 0.11) would rescue it, but the choice between two motions
    # then rests on the templates alone, so it needs the switch margin (0.3 here)
    tie = replace(_rec("move back", False, "ambiguous", excess=-0.5, conf=0.2),
                  nbest=(("move back", -10.0), ("move up", -10.0003)))
    m = _match(move_back=1.0, move_up=1.11)
    base = replace(CFG, template_min_margin=0.0, motion_guard=True, motion_tie_margin=0.0)
    assert combine(tie, m, base).tag == "back"  # without the tie part
    guard = replace(base, motion_tie_margin=0.02)
    r = combine(tie, m, guard)
    assert not r.accepted and r.reason == "motion_conflict" and r.runner_up == "move up"
    assert combine(tie, _match(move_back=1.0, move_up=1.35), guard).tag == "back"  # margin 0.35 >= 0.3
    # a tie with a sentence that moves nothing ("yes") is test 3's business only: the rescue stands
    yes = replace(tie, nbest=(("move back", -10.0), ("yes", -10.0003)))
    assert combine(yes, m, guard).tag == "back"
    # a competitor farther than the tie margin (still ambiguous for test 3) is not a tie
    near = replace(tie, nbest=(("move back", -10.0), ("move up", -10.03)))
    assert combine(near, m, guard).tag == "back"
    # a decoder accept is not a tie: untouched
    ok = replace(_rec("move back", True, "ok"), nbest=(("move back", -10.0), ("move up", -10.2)))
    assert combine(ok, m, guard).tag == "back"

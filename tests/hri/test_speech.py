"""Table II grammar, typed-text input, recogniser on espeak-ng speech, out-of-grammar rejection, CLI."""

from __future__ import annotations

import json
import wave
from pathlib import Path

import numpy as np
import pytest

from dressbot.hri.audio import Audio, load_wav, write_wav
from dressbot.hri.grammar import TAGS, UTTERANCES, jsgf_grammar, parse_text
from dressbot.hri.tts import espeak_available, phrase, synthesize

needs_espeak = pytest.mark.skipif(not espeak_available(), reason="espeak-ng is not installed")

#: clearly out-of-grammar requests a user might say to a dressing robot
OUT_OF_GRAMMAR = [
    "hello there how are you",
    "what time is it",
    "good morning",
    "thank you very much",
    "please help me",
    "bring me the newspaper",
    "the weather is nice",
    "open the window please",
    "turn left",
    "banana",
]


def test_table_ii_has_fifteen_sentences_and_every_tag() -> None:
    assert len(UTTERANCES) == 15 + 2  # Table II and the read-back answers "yes"/"no" (issue 15)
    assert set(UTTERANCES.values()) == set(TAGS)
    assert UTTERANCES["take the yellow shoe"] == "yellow" and UTTERANCES["move back"] == "back"
    gram = jsgf_grammar()
    assert gram.startswith("#JSGF V1.0;") and "take the (blue | red | green | yellow) shoe" in gram


@pytest.mark.parametrize(
    ("typed", "tag"),
    [("Take the blue shoe!", "blue"), ("that's okay", "ok"), ("That’s OK.", "ok"), ("move backwards", "back"),
     ("  BEGIN ", "start"), ("forward", "forward"), ("abort", "abort")],
)
def test_typed_text_gives_the_same_tags(typed: str, tag: str) -> None:
    cmd = parse_text(typed)
    assert cmd is not None and cmd.tag == tag


@pytest.mark.parametrize("typed", ["take the purple shoe", "hello", "", "move", "take shoe"])
def test_typed_text_outside_the_grammar_is_rejected(typed: str) -> None:
    assert parse_text(typed) is None


def test_wav_loader_resamples_and_mixes(tmp_path: Path) -> None:
    rate = 44100
    t = np.arange(rate) / rate
    tone = (8000 * np.sin(2 * np.pi * 440 * t)).astype("<i2")
    stereo = np.stack([tone, tone], axis=1)
    path = tmp_path / "tone.wav"
    with wave.open(str(path), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(stereo.tobytes())
    a = load_wav(path)
    assert a.rate_hz == 16000 and abs(a.duration_s - 1.0) < 1e-3
    spec = np.abs(np.fft.rfft(a.samples.astype(float)))
    assert abs(np.argmax(spec) * a.rate_hz / len(a.samples) - 440) < 2  # the tone survives resampling


def test_wav_loader_rejects_non_wav(tmp_path: Path) -> None:
    from dressbot.core.errors import InputError

    p = tmp_path / "x.wav"
    p.write_bytes(b"not a wav")
    with pytest.raises(InputError, match="not a PCM WAV"):
        load_wav(p)


@pytest.fixture(scope="module")
def recognizer():  # type: ignore[no-untyped-def]
    from dressbot.hri.speech import SpeechRecognizer

    return SpeechRecognizer()


@needs_espeak
@pytest.mark.parametrize("utterance", list(UTTERANCES))
def test_every_table_ii_utterance_is_recognised(recognizer, utterance: str) -> None:  # type: ignore[no-untyped-def]
    rec = recognizer.recognize(synthesize(utterance))
    assert rec.accepted, rec
    assert rec.tag == UTTERANCES[utterance] and rec.text == utterance


@needs_espeak
@pytest.mark.parametrize("utterance", OUT_OF_GRAMMAR)
def test_out_of_grammar_speech_is_rejected(recognizer, utterance: str) -> None:  # type: ignore[no-untyped-def]
    rec = recognizer.recognize(synthesize(utterance))
    assert not rec.accepted and rec.tag is None, rec
    assert rec.reason in ("no_speech", "partial", "out_of_grammar", "ambiguous", "template_disagrees",
                          "motion_conflict")


def test_silence_is_rejected(recognizer) -> None:  # type: ignore[no-untyped-def]
    rec = recognizer.recognize(Audio(np.zeros(16000, dtype=np.int16), 16000))
    assert not rec.accepted and rec.tag is None


@needs_espeak
def test_cli_recognize_json_any_rate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.cli.main import main
    from dressbot.hri.audio import resample, to_int16

    a = synthesize("take the green shoe")
    up = Audio(to_int16(resample(a.samples.astype(float), 16000, 48000)), 48000)  # Kinect 2 rate
    path = write_wav(tmp_path / "green.wav", up)
    assert main(["hri", "recognize", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["text"] == "take the green shoe" and out["tag"] == "green" and out["accepted"] is True
    assert 0.5 <= out["confidence"] <= 1.0 and out["reason"] == "ok"


def test_vocabulary_phrases() -> None:
    assert phrase("ready") == "ready to help"
    assert phrase("taking", color="red") == "taking the red shoe"
    assert phrase("approach") == "please, approach"


#: the misrecognitions of issue 15 (default voice, clean): each was accepted as a command before
ISSUE_15_NEAR_MISSES = ["take the violet shoe", "bring me the red shoes", "that is not ok"]


@needs_espeak
@pytest.mark.parametrize("utterance", ISSUE_15_NEAR_MISSES)
def test_issue_15_near_misses_are_rejected(recognizer, utterance: str) -> None:  # type: ignore[no-untyped-def]
    rec = recognizer.recognize(synthesize(utterance))
    assert not rec.accepted and rec.tag is None, rec
    assert rec.confidence < 0.5


@needs_espeak
def test_move_back_in_a_scottish_voice_is_never_up(recognizer) -> None:  # type: ignore[no-untyped-def]
    # issue 15: "move back" was accepted as "up"; the N-best margin test rejects the ambiguous decode
    rec = recognizer.recognize(synthesize("move back", voice="en-gb-scotland"))
    assert rec.tag in (None, "back"), rec
    assert rec.text == "move back" or not rec.accepted


def test_decide_tests_and_confidence() -> None:
    from dressbot.hri.speech import RecognizerConfig, decide

    cfg = RecognizerConfig(word_max_gap=(("move", 2.0), ("up", 3.0), ("<sil>", 1.5), ("stop", 4.0)), gap_offset=0.0,
                           min_nbest_margin=0.07)
    at_threshold = decide("move up", [("move", 30, 2.0), ("up", 20, 3.0)], 1.0, cfg)
    assert at_threshold.accepted and at_threshold.tag == "up"
    assert at_threshold.confidence == pytest.approx(0.5)  # exactly at the word threshold
    over = decide("move up", [("move", 30, 1.0), ("up", 20, 3.2)], 1.0, cfg)
    assert not over.accepted and over.reason == "out_of_grammar" and over.worst_word == "up"
    assert over.gap_excess_nats_per_frame == pytest.approx(0.2)
    # a silence forced over speech counts like a word (unknown fillers use the <sil> threshold)
    sil = decide("move up", [("move", 30, 1.0), ("[NOISE]", 20, 1.6), ("up", 20, 1.0)], 1.0, cfg)
    assert not sil.accepted and sil.worst_word == "[NOISE]"
    # ... but leading and trailing silence (room noise) is not tested
    edges = decide("move up", [("<sil>", 20, 9.0), ("move", 30, 1.0), ("up", 20, 1.0), ("<sil>", 20, 9.0)], 1.0, cfg)
    assert edges.accepted and [w for w, _g in edges.segment_gaps] == ["move", "up"]
    # a close runner-up with another tag rejects a motion command, but not "stop"
    amb = decide("move up", [("move", 30, 1.0), ("up", 20, 1.0)], 0.05, cfg)
    assert not amb.accepted and amb.reason == "ambiguous" and amb.confidence < 0.5
    stop = decide("stop", [("stop", 30, 1.0)], 0.01, cfg)
    assert stop.accepted and stop.tag == "stop" and stop.confidence > 0.5
    lenient = decide("move up", [("move", 30, 1.0), ("up", 20, 3.2)], 1.0,
                     RecognizerConfig(word_max_gap=cfg.word_max_gap, gap_offset=0.5, min_nbest_margin=0.07))
    assert lenient.accepted


def test_skip_confirmation_threshold_is_above_acceptance() -> None:
    from dressbot.hri.speech import SKIP_CONFIRMATION_MIN_CONFIDENCE, skip_confirmation_allowed

    assert 0.5 < SKIP_CONFIRMATION_MIN_CONFIDENCE <= 1.0
    assert skip_confirmation_allowed(SKIP_CONFIRMATION_MIN_CONFIDENCE)
    assert not skip_confirmation_allowed(SKIP_CONFIRMATION_MIN_CONFIDENCE - 0.01)


def test_eval_set_parts_are_disjoint_speakers() -> None:
    from dressbot.hri.rejection_roc import load_eval_set

    tun, held = load_eval_set("tuning"), load_eval_set("heldout")
    tv = {v for v, _r, _p in tun.speakers}
    hv = {v for v, _r, _p in held.speakers}
    assert not tv & hv
    # no held-out variant is used in tuning (a variant is the part after '+')
    assert not {v.split("+")[1] for v in hv} & {v.split("+")[1] for v in tv if "+" in v}
    for part in (tun, held):
        assert {t for t, e, g in part.items if g == "in"} == set(UTTERANCES)
        assert all(e == "reject" for _t, e, g in part.items if g != "in")
        assert any(s == float("inf") for s in part.snr_db) and min(part.snr_db) == 15.0
    assert {"take the violet shoe", "bring me the red shoes", "that is not ok"} <= {t for t, _e, _g in held.items}


def test_eval_set_rejects_unknown_split() -> None:
    from dressbot.core.errors import InputError
    from dressbot.hri.rejection_roc import load_eval_set

    with pytest.raises(InputError, match="unknown split"):
        load_eval_set("test")


def test_threshold_fit_and_rates_on_records() -> None:
    from dressbot.hri.rejection_roc import fit_word_thresholds, rates
    from dressbot.hri.speech import RecognizerConfig

    def rec(text: str, expect: str, group: str, decoded: str, gaps: list[list[object]]):  # type: ignore[no-untyped-def]
        return {"text": text, "expect": expect, "group": group, "decoded": decoded, "complete": decoded in UTTERANCES,
                "segment_gaps": gaps, "nbest_margin": 1.0, "snr_db": 30.0, "voice": "v"}

    tuning = [rec("move up", "up", "in", "move up", [["move", 1.0], ["up", 2.004]]),
              rec("move up", "up", "in", "move up", [["move", 1.5], ["up", 1.0]]),
              rec("move back", "back", "in", "move up", [["move", 9.0], ["up", 9.0]]),  # wrong: not fitted
              rec("move it", "reject", "near", "move up", [["move", 1.2], ["up", 2.5]])]
    thr = fit_word_thresholds(tuning)
    assert thr == {"move": 1.5, "up": 2.01}
    r = rates(tuning, RecognizerConfig(word_max_gap=tuple(thr.items()), gap_offset=0.0))
    assert r["accepted_right"] == pytest.approx(2 / 3) and r["wrong_tag"] == 0 and r["rejected_near"] == 1.0
    lenient = rates(tuning, RecognizerConfig(word_max_gap=tuple(thr.items()), gap_offset=10.0))
    assert lenient["wrong_motion"] == 1 and lenient["accepted_as_motion_near_out"] == 1


def _gap_record(voice: str, gap_up: float, group: str = "in") -> dict:
    """A decoder record of "move up" (in-grammar) or "move it" (a near-miss) whose "up" scores ``gap_up``."""
    text, expect = ("move up", "up") if group == "in" else ("move it", "reject")
    return {"text": text, "expect": expect, "group": group, "decoded": "move up", "complete": True,
            "segment_gaps": [["move", 1.0], ["up", gap_up]], "nbest_margin": 1.0, "snr_db": 30.0,
            "voice": voice}


def test_cross_validation_refits_the_word_thresholds_without_the_left_out_speakers() -> None:
    from dressbot.hri.rejection_roc import accent, cross_validated_rates, fit_word_thresholds, rates
    from dressbot.hri.speech import RecognizerConfig

    assert accent("en-gb-scotland+m4") == "en-gb-scotland" and accent("en-us") == "en-us"

    # the accent en-gb's "up" scores a larger gap than en-us's: fitted on everyone it is accepted, but
    # with its accent left out the thresholds come from en-us alone and reject it
    tuning = [_gap_record("en-us", 1.0), _gap_record("en-us+f2", 1.2), _gap_record("en-gb+m1", 3.0),
              _gap_record("en-gb+f4", 3.1), _gap_record("en-us", 9.0, "near")]
    cfg = RecognizerConfig(word_max_gap=tuple(fit_word_thresholds(tuning).items()), gap_offset=0.0, templates=False)
    assert rates(tuning, cfg)["accepted_right"] == 1.0
    by_accent = cross_validated_rates(tuning, cfg, "accent")
    assert by_accent["accepted_right"] == pytest.approx(2 / 4)  # both en-gb speakers rejected
    assert by_accent["rejected_near_out"] == 1.0
    # leaving one speaker out, the other en-gb speaker's gap still sets the threshold: only en-gb+f4 (3.1)
    # is rejected, by en-gb+m1's 3.0; the en-us speakers and en-gb+m1 are under 3.1
    by_voice = cross_validated_rates(tuning, cfg, "voice")
    assert by_voice["accepted_right"] == pytest.approx(3 / 4)


def test_cross_validated_choice_never_trades_rejection_for_acceptance() -> None:
    from dataclasses import replace

    from dressbot.hri.rejection_roc import cross_validated_choice, fit_word_thresholds
    from dressbot.hri.speech import RecognizerConfig

    # "up" gaps: en-us 1.0 / 1.0, en-gb 1.4 / 1.45 (so leaving en-gb out its speakers need an offset of
    # ~0.45 over en-us's 1.0); a near-miss at 2.0 is accepted from an offset of 0.55 over 1.45 on
    tuning = [_gap_record("en-us", 1.0), _gap_record("en-us+f2", 1.0), _gap_record("en-gb+m1", 1.4),
              _gap_record("en-gb+f4", 1.45), _gap_record("en-us", 2.0, "near")]
    ref = RecognizerConfig(word_max_gap=tuple(fit_word_thresholds(tuning).items()), gap_offset=0.3, templates=False)
    cfg, table = cross_validated_choice(tuning, ref)
    # 0.3 loses en-gb when its accent is left out, 0.7 also accepts the near-miss (rejection below the
    # reference's): 0.5 is the one admissible gain; test 4's thresholds play no part without templates, so
    # the fewest changes keep them as they were
    assert cfg.gap_offset == 0.5
    assert cfg == replace(ref, gap_offset=0.5)
    assert not any(t["admissible"] for t in table if t["gap_offset"] == 0.7)


def _tie_record(voice: str, text: str, group: str, decoded: str, competitor: str, margin: float) -> dict:
    """A record the decoder finds ambiguous (``competitor`` ``margin`` behind) and the templates rescue."""
    expect = UTTERANCES.get(text, "reject") if group == "in" else "reject"
    return {"text": text, "expect": expect, "group": group, "decoded": decoded, "complete": True,
            "segment_gaps": [[w, 1.0] for w in decoded.split()], "nbest_margin": margin, "snr_db": 30.0,
            "voice": voice, "nbest": [[decoded, -10.0], [competitor, -10.0 - margin]],
            "template_distances": [[decoded, 1.0], [competitor, 1.1]], "aligned_gaps": None}


def test_motion_tie_margin_is_the_widest_that_costs_no_correct_command() -> None:
    from dataclasses import replace

    from dressbot.hri.rejection_roc import _decision, choose_motion_tie_margin, fit_word_thresholds
    from dressbot.hri.speech import RecognizerConfig

    # correct "move up"s tied 0.035 / 0.045 behind "move down"; a near-miss "move it" heard as "move up"
    # with "move back" 0.005 behind: every rescue is by the templates (margin 0.1 < the switch's 0.4)
    tuning = [_tie_record("en-us", "move up", "in", "move up", "move down", 0.035),
              _tie_record("en-gb+m1", "move up", "in", "move up", "move down", 0.045),
              _tie_record("en-us+f2", "move it", "near", "move up", "move back", 0.005)]
    cfg = RecognizerConfig(word_max_gap=tuple(fit_word_thresholds(tuning).items()), template_min_margin=0.0,
                           template_switch_margin=0.4, motion_tie_margin=0.0)
    assert _decision(dict(tuning[2]), cfg)[:2] == (True, "up")  # without the tie part: accepted as a motion
    margin, table = choose_motion_tie_margin(tuning, cfg)
    assert margin == 0.03  # 0.04 would lose the first correct command
    assert [round(t["accent_out"]["accepted_right"], 3) for t in table][3:6] == [1.0, 0.5, 0.0]
    assert _decision(dict(tuning[2]), replace(cfg, motion_tie_margin=margin))[0] is False


def test_front_end_options_reach_the_decoder_over_the_models_feat_params() -> None:
    pytest.importorskip("pocketsphinx")
    from dressbot.hri.speech import RecognizerConfig, SpeechRecognizer

    # the model's feat.params (batch CMN, noise removal on) win over plain Config values, so the
    # recogniser writes a changed copy; None keeps the model's own
    default = SpeechRecognizer(RecognizerConfig())._decoder.config
    assert (default["cmn"], default["remove_noise"]) == ("batch", True)
    changed = SpeechRecognizer(RecognizerConfig(cmn="live", remove_noise=False))._decoder.config
    assert (changed["cmn"], changed["remove_noise"]) == ("live", False)

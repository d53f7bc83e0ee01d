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
    assert rec.reason in ("no_speech", "partial", "out_of_grammar", "near_miss")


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


def test_vocabulary_phrases() -> None:
    assert phrase("ready") == "ready to help"
    assert phrase("taking", color="red") == "taking the red shoe"
    assert phrase("approach") == "please, approach"


def test_near_miss_grammar_has_no_command_and_complete_dictionary(recognizer) -> None:  # type: ignore[no-untyped-def]
    from dressbot.hri.grammar import NEAR_MISS_JSGF, NEAR_MISS_SENTENCES

    assert not set(NEAR_MISS_SENTENCES) & set(UTTERANCES)
    assert "take the purple shoe" in NEAR_MISS_SENTENCES and "take the purple shoe" in NEAR_MISS_JSGF
    # the decoder loaded both grammars (a missing pronunciation would have raised)
    assert recognizer.config.near_miss


def test_rejection_roc_rates_and_operating_point() -> None:
    from dressbot.hri.rejection_roc import analyse, rates

    def rec(split: str, kind: str, margin: float, tag: str | None = "blue", reason: str = "ok"):  # type: ignore[no-untyped-def]
        return {"split": split, "kind": kind, "reason": reason, "tag": tag, "want": "blue" if kind == "in" else None,
                "margin": margin}

    recs = []
    for split in ("selection", "evaluation"):
        recs += [rec(split, "in", m) for m in (-2.0, -1.0, -0.5, 0.4)]
        recs += [rec(split, "near", m) for m in (-0.8, 0.5, 1.5, 2.0)]
        recs += [rec(split, "far", 3.0, reason="out_of_grammar")]
    before = rates(recs[:9], None)
    assert before["false_reject"] == 0.0 and before["false_accept_near"] == 1.0 and before["false_accept_far"] == 0.0
    res = analyse(recs)
    # the strictest margin that rejects no command more than before (FR rise <= 2 %): just above 0.4
    assert res["chosen_margin_nats_per_frame"] == pytest.approx(0.4)
    assert res["evaluation"]["after"]["false_accept_near"] == pytest.approx(0.25)
    assert res["evaluation"]["after"]["false_reject"] == 0.0

"""Grammar-based speech recognition with out-of-grammar rejection (seed 002, §II-C1).

The paper used the Microsoft Speech Platform with an XML grammar of Table II; here the same grammar
(JSGF, :mod:`dressbot.hri.grammar`) is decoded by pocketsphinx 5 with its bundled en-us acoustic model,
on 16 kHz mono audio.

A grammar decoder always returns the grammar sentence closest to whatever was said, so rejection is
explicit and uses two tests:

1. *complete sentence*: pocketsphinx returns the best partial path when no grammar sentence survives
   the search (e.g. ``"take the blue"``); anything that is not a whole sentence of the grammar is
   rejected;
2. *competing phone loop*: the same audio is decoded with an unconstrained phone loop (pocketsphinx's
   all-phone search with its en-us phonetic language model). Over the speech frames of the grammar
   hypothesis, the phone loop's acoustic log-likelihood is never below the grammar path's; the gap per
   frame [nats] is small when the words fit the audio and large when the grammar had to force words
   onto other speech. The utterance is rejected when the gap exceeds
   :attr:`RecognizerConfig.max_gap_nats_per_frame`;
3. *competing near-miss grammar* (garbage model): the same audio is decoded with a second grammar of
   sentences that share most words with a command but are not commands (``"take the purple shoe"``,
   ``"move it"``, ``"start"``, ...; :data:`dressbot.hri.grammar.NEAR_MISS_JSGF`). The margin
   (near-miss minus command acoustic log-likelihood per speech frame [nats/frame]) is positive when a
   near-miss sentence explains the audio better; the utterance is rejected when the margin exceeds
   :attr:`RecognizerConfig.max_near_margin_nats_per_frame`.

A "stop" is accepted up to 5.0 nats/frame (a false "stop" only halts the robot; a missed one is the
costly error). The phone-loop threshold (4.0 nats/frame) was chosen on espeak-ng speech of five voices (en-us, en-us+f3,
en-029, en-gb-scotland, en-gb-x-rp+m3) saying the 15 Table II sentences and 20 out-of-grammar phrases.
The near-miss margin was chosen on a held-out selection set (voices and phrases that neither the tests
nor the study use) from its ROC, ``dressbot.hri.rejection_roc``; docs/shoe.md has the ROC and the false
accept / false reject rates before and after on a separate evaluation set.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import threading
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import DressbotError
from dressbot.hri.audio import RECOGNIZER_RATE_HZ, Audio, load_wav, resample, to_int16
from dressbot.hri.grammar import NEAR_MISS_JSGF, NEAR_MISS_SENTENCES, NEAR_MISS_WORDS, UTTERANCES, WORDS, jsgf_grammar

log = logging.getLogger(__name__)

_FILLERS = ("<s>", "</s>", "<sil>", "[NOISE]", "NULL")
#: pronunciations added to CMUdict's (US English) for other accents: British "stop" has the
#: rounded vowel of "thought" in the en-us phone set
EXTRA_PRONUNCIATIONS: dict[str, tuple[str, ...]] = {
    "stop": ("S T AO P",),
}
#: pocketsphinx frame rate (10 ms frames) [1/s]
FRAMES_PER_S = 100.0


@dataclass(frozen=True)
class RecognizerConfig:
    """Recogniser parameters.

    Attributes:
        max_gap_nats_per_frame: reject when the phone loop beats the grammar path by more than this
            acoustic log-likelihood per speech frame [nats/frame].
        max_gap_by_tag: more lenient thresholds for commands whose false acceptance is harmless:
            "stop" only halts the robot, and a missed "stop" is the costly error (chosen: 5.0).
        near_miss: decode with the competing near-miss grammar (test 3).
        max_near_margin_nats_per_frame: reject when the near-miss grammar beats the command grammar by
            more than this acoustic log-likelihood per speech frame [nats/frame] (chosen on a held-out
            ROC, docs/shoe.md).
        near_margin_by_tag: per-tag margins overriding it.
        min_speech_frames: reject shorter speech (10 ms frames).
        dither_rms: RMS of the deterministic white noise added before decoding [int16 LSB]; the acoustic
            model needs a noise floor (digital silence, as from a synthesiser, breaks the search).
        dither_seed: seed of that noise (fixed, so recognition is deterministic).
        beam: pocketsphinx HMM beam (default of pocketsphinx 5).
        wbeam: pocketsphinx word-exit beam (default of pocketsphinx 5).
    """

    max_gap_nats_per_frame: float = 4.0
    max_gap_by_tag: tuple[tuple[str, float], ...] = (("stop", 5.0),)
    near_miss: bool = True
    max_near_margin_nats_per_frame: float = 1.35
    near_margin_by_tag: tuple[tuple[str, float], ...] = ()
    min_speech_frames: int = 10
    dither_rms: float = 30.0
    dither_seed: int = 0
    beam: float = 1e-48
    wbeam: float = 7e-29


@dataclass(frozen=True)
class Recognition:
    """Result of recognising one utterance.

    Attributes:
        text: the decoded grammar sentence ("" if none).
        tag: its semantic tag when accepted, else None.
        accepted: True if the utterance is a command.
        reason: ``"ok"``, ``"no_speech"``, ``"partial"``, ``"out_of_grammar"`` or ``"near_miss"``.
        gap_nats_per_frame: phone-loop minus grammar acoustic score per speech frame [nats/frame]
            (NaN when not computed).
        near_margin_nats_per_frame: near-miss minus command grammar acoustic score per speech frame
            [nats/frame] (NaN when not computed).
        near_text: the near-miss grammar's best sentence ("" if not decoded).
        duration_s: audio length [s].
    """

    text: str
    tag: str | None
    accepted: bool
    reason: str
    gap_nats_per_frame: float
    duration_s: float
    near_margin_nats_per_frame: float = float("nan")
    near_text: str = ""

    def to_json(self) -> dict[str, Any]:
        """JSON object ``{"text", "tag", "accepted", "reason", "gap_nats_per_frame", "duration_s"}``."""
        d = asdict(self)
        for k in ("gap_nats_per_frame", "near_margin_nats_per_frame"):
            if not math.isfinite(d[k]):
                d[k] = None
        return d


def _ln(p: float) -> float:
    # pocketsphinx's Python API reports densities exp(log score); an underflow to 0 is a very poor fit
    return math.log(p) if p > 0.0 else -745.0


def _pocketsphinx() -> Any:
    try:
        import pocketsphinx
    except ModuleNotFoundError:
        raise DressbotError(
            "speech recognition needs the Python package 'pocketsphinx'", hint="run scripts/setup.sh"
        ) from None
    return pocketsphinx


class SpeechRecognizer:
    """Table II grammar recogniser with out-of-grammar rejection (thread-safe; one decoder inside).

    Args:
        config: rejection and search parameters.
    """

    def __init__(self, config: RecognizerConfig | None = None) -> None:
        self.config = config or RecognizerConfig()
        ps = _pocketsphinx()
        model = Path(ps.get_model_path("en-us"))
        dict_text = self._grammar_dictionary(model / "cmudict-en-us.dict")
        fd, dict_path = tempfile.mkstemp(prefix="dressbot-", suffix=".dict")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(dict_text)
            cfg = ps.Config(
                hmm=str(model / "en-us"),
                dict=dict_path,
                lm=None,
                samprate=RECOGNIZER_RATE_HZ,
                beam=self.config.beam,
                wbeam=self.config.wbeam,
                loglevel="FATAL",
            )
            self._decoder = ps.Decoder(cfg)
        finally:
            os.unlink(dict_path)
        self._decoder.add_jsgf_string("grammar", jsgf_grammar())
        self._decoder.add_allphone_file("phones", str(model / "en-us-phone.lm.bin"))
        self._decoder.add_jsgf_string("near", NEAR_MISS_JSGF)
        self._lock = threading.Lock()

    @staticmethod
    def _grammar_dictionary(cmudict: Path) -> str:
        wanted = set(WORDS) | set(NEAR_MISS_WORDS)
        lines = []
        with cmudict.open(encoding="utf-8") as fh:
            for line in fh:
                head = line.split(" ", 1)[0]
                if head.split("(", 1)[0] in wanted:
                    lines.append(line.rstrip("\n"))
        found = {ln.split(" ", 1)[0].split("(", 1)[0] for ln in lines}
        for word, prons in EXTRA_PRONUNCIATIONS.items():
            if word in wanted:
                n = sum(1 for ln in lines if ln.split(" ", 1)[0].split("(", 1)[0] == word)
                lines += [f"{word}({n + 1 + i}) {pron}" for i, pron in enumerate(prons)]
        missing = wanted - found
        if missing:
            raise DressbotError(f"pronunciation dictionary {cmudict} lacks {sorted(missing)}")
        return "\n".join(lines) + "\n"

    def _decode(self, pcm: bytes, search: str) -> tuple[str, list[tuple[str, int, int, float]]]:
        dec = self._decoder
        dec.activate_search(search)
        dec.start_utt()
        dec.process_raw(pcm, full_utt=True)
        dec.end_utt()
        hyp = dec.hyp()
        if hyp is None:
            return "", []
        segs = [(s.word, int(s.start_frame), int(s.end_frame), _ln(s.ascore)) for s in dec.seg()]
        return str(hyp.hypstr), segs

    def recognize(self, audio: Audio) -> Recognition:
        """Recognise one utterance (any sample rate; resampled to 16 kHz)."""
        if audio.rate_hz != RECOGNIZER_RATE_HZ:
            audio = Audio(to_int16(resample(audio.samples.astype(float), audio.rate_hz, RECOGNIZER_RATE_HZ)),
                          RECOGNIZER_RATE_HZ)
        dur = audio.duration_s
        x = audio.samples.astype(np.float64)
        if self.config.dither_rms > 0:
            x = x + np.random.default_rng(self.config.dither_seed).normal(0.0, self.config.dither_rms, x.shape)
        pcm = to_int16(x).astype("<i2").tobytes()
        with self._lock:
            text, segs = self._decode(pcm, "grammar")
            words = [s for s in segs if s[0] not in _FILLERS and not s[0].startswith("+")]
            if not words:
                return Recognition("", None, False, "no_speech", float("nan"), dur)
            f0, f1 = words[0][1], words[-1][2]
            n_frames = f1 - f0 + 1
            if n_frames < self.config.min_speech_frames:
                return Recognition(text, None, False, "no_speech", float("nan"), dur)
            if text not in UTTERANCES:
                return Recognition(text, None, False, "partial", float("nan"), dur)
            _, phone_segs = self._decode(pcm, "phones")
        grammar_ll = sum(s[3] for s in words)
        phone_ll = 0.0
        for w, a, b, ll in phone_segs:
            if w in ("<s>", "</s>"):
                continue
            overlap = min(b, f1) - max(a, f0) + 1
            if overlap > 0:  # share of the phone's score inside the speech span (uniform per frame)
                phone_ll += ll * overlap / (b - a + 1)
        gap = (phone_ll - grammar_ll) / n_frames
        tag = UTTERANCES[text]
        margin, near_text = float("nan"), ""
        if self.config.near_miss:
            with self._lock:
                near_text, near_segs = self._decode(pcm, "near")
            if near_segs and near_text in NEAR_MISS_SENTENCES:  # a partial path is no competitor
                # both searches cover the whole utterance (words, silences and fillers): compare the
                # total acoustic scores of the two best paths, per speech frame of the command
                grammar_total = sum(sg[3] for sg in segs)
                margin = (sum(sg[3] for sg in near_segs) - grammar_total) / n_frames
        limit = dict(self.config.max_gap_by_tag).get(tag, self.config.max_gap_nats_per_frame)
        if gap > limit:
            return Recognition(text, None, False, "out_of_grammar", gap, dur, margin, near_text)
        near_limit = dict(self.config.near_margin_by_tag).get(tag, self.config.max_near_margin_nats_per_frame)
        if math.isfinite(margin) and margin > near_limit:
            return Recognition(text, None, False, "near_miss", gap, dur, margin, near_text)
        return Recognition(text, tag, True, "ok", gap, dur, margin, near_text)

    def recognize_file(self, path: str | Path) -> Recognition:
        """Recognise a WAV file (any rate and channel count)."""
        return self.recognize(load_wav(path))


_shared: SpeechRecognizer | None = None
_shared_lock = threading.Lock()


def shared_recognizer() -> SpeechRecognizer:
    """One default-configured recogniser per process (the decoder takes ~0.3 s to load)."""
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = SpeechRecognizer()
        return _shared

"""Grammar-based speech recognition with out-of-grammar rejection (seed 002, §II-C1).

The paper used the Microsoft Speech Platform with an XML grammar of Table II; here the same grammar
(JSGF, :mod:`dressbot.hri.grammar`) is decoded by pocketsphinx 5 with its bundled en-us acoustic model,
on 16 kHz mono audio.

A grammar decoder always returns the grammar sentence closest to whatever was said, so rejection is
explicit and uses the recogniser's own evidence (issue 15; measured on the tuning part of the
evaluation set, :mod:`dressbot.hri.rejection_roc`, docs/shoe.md):

1. *complete sentence*: pocketsphinx returns the best partial path when no grammar sentence survives
   the search (e.g. ``"take the blue"``); anything that is not a whole sentence is rejected;
2. *per-word phone-loop garbage test*: the same audio is decoded with an unconstrained phone loop
   (pocketsphinx's all-phone search). For every segment of the grammar path (each word, and each
   silence the grammar put between words) the phone loop's acoustic log-likelihood over the same frames
   minus the segment's is its *gap* [nats/frame]; a word forced onto other speech ("blue" over
   "violet", a silence over "is not" in "that is not ok") has a large gap. Each word has its own
   threshold, :data:`WORD_MAX_GAP` (the largest gap of that word over the correctly decoded tuning
   utterances); the utterance is rejected when any segment from the first to the last word exceeds
   its word's threshold (leading and trailing silence is room noise, not evidence). The whole
   utterance's average gap (the earlier test) dilutes one wrong word among right ones;
3. *N-best margin* for the commands that move the arm or release the shoe
   (:data:`dressbot.hri.grammar.MOTION_TAGS`) and the read-back answers "yes" (which starts a motion)
   and "no" (:data:`MARGIN_TAGS`): the grammar search's N-best list (40 paths) is read for
   the best complete sentence with another tag; when its score is within
   :attr:`RecognizerConfig.min_nbest_margin` of the best path (``"move back"`` heard as ``"move up"``
   with ``"move back"`` a close second), the utterance is rejected.

4. *template matching* (a second classifier that does not use pocketsphinx's acoustic model,
   :mod:`dressbot.hri.templates`: MFCC + DTW against every grammar sentence synthesised in 20 espeak-ng
   template voices that are none of the evaluation set's speakers): a command the decoder accepted is
   vetoed (``"template_disagrees"``) when another tag's templates are closer by more than
   :data:`TEMPLATE_VETO_MARGIN`; a complete sentence the decoder rejected as ambiguous, or as out of
   grammar by at most :data:`TEMPLATE_MAX_EXCESS`, is accepted when its own templates are closest by at
   least :data:`TEMPLATE_MIN_MARGIN`; and when the decoder's path failed and the templates prefer another
   sentence by at least :data:`TEMPLATE_SWITCH_MARGIN`, that sentence is forced onto the audio (a
   one-sentence grammar) and accepted if it passes test 2 (with the same excess allowance). A command
   the decoder accepted is never replaced by another one.

5. *no motion swap* (structural, :func:`motion_conflict`; fourth session): a motion command that tests
   1-4 accepted is rejected (``"motion_conflict"``: ask again) when the evidence also supports another
   motion command -- the decoder's own path names one (its complete sentence, or a colour/direction
   word of a partial path), or its N-best list has one within :data:`MOTION_NBEST_MARGIN` of the best
   path, or the templates have one within :data:`MOTION_TEMPLATE_MARGIN` of the accepted sentence. So
   test 4 can complete a partial path or rescue a rejected one, but never turns the decoder's "move
   back" into "move down". "stop" and "abort" are not motion commands and are never held back by it.
   Its tie part (:func:`motion_tie`, sixth session): when test 3 found another motion command within
   :data:`MOTION_TIE_MARGIN` of the decoder's best path (a tie the decoder cannot break), a rescue by
   test 4 lets the templates alone choose between two motions, so it needs test 4's switch margin.

``confidence`` in [0, 1] summarises tests 2 and 3 (test 4 takes the smaller of that and
``sigmoid(template margin term / 0.05)``, again 0.5 at its threshold): ``sigmoid(-excess / 0.5)`` with
``excess`` the largest segment gap minus its word's threshold [nats/frame], and for the tags of test 3
the smaller of that and
``sigmoid((margin - min_nbest_margin) / 0.02)``; it is exactly 0.5 at either test's threshold, so an
accepted command has confidence >= 0.5 (a test 5 rejection reports at most 0.49).
:data:`SKIP_CONFIRMATION_MIN_CONFIDENCE` is the level above which
no out-of-grammar, near-miss or misrecognised utterance of the tuning set scored.

Measured and not used: a second "near-miss" grammar competing with the commands (the earlier test 3)
gave no gain at the operating point and cost a third decode; a phone-loop filler inside the JSGF
grammar (``take the <phones>+ shoe``, keyword spotting against a garbage loop) is exact but the FSG
search over it took 190 s per utterance.
"""

from __future__ import annotations

import itertools
import logging
import math
import os
import tempfile
import threading
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import DressbotError
from dressbot.hri.audio import RECOGNIZER_RATE_HZ, Audio, load_wav, resample, to_int16
from dressbot.hri.grammar import COLORS, DIRECTIONS, MOTION_TAGS, TAG_TO_TEXT, UTTERANCES, WORDS, jsgf_grammar

log = logging.getLogger(__name__)

_FILLERS = ("<s>", "</s>", "<sil>", "[NOISE]", "NULL")
#: pronunciations added to CMUdict's (US English) for other accents: British "stop" has the
#: rounded vowel of "thought" in the en-us phone set
EXTRA_PRONUNCIATIONS: dict[str, tuple[str, ...]] = {
    "stop": ("S T AO P",),
}
#: pocketsphinx frame rate (10 ms frames) [1/s]
FRAMES_PER_S = 100.0

#: per-word rejection thresholds: the largest phone-loop gap [nats/frame] of each grammar word over the
#: in-grammar utterances of the evaluation set's tuning part that were decoded to their own sentence
#: (8 espeak-ng speakers x clean/30/15 dB; ``dressbot hri roc`` refits and prints them, rounded up to
#: 0.01). A silence or filler *between* words uses :data:`FILLER_MAX_GAP`. Refitted 2026-12-22 by the
#: full re-run with "yes"/"no" in the grammar and the phone loop over the words only (docs/shoe.md).
WORD_MAX_GAP: dict[str, float] = {
    "abort": 4.15, "back": 4.49, "begin": 4.8, "blue": 4.26, "calibrate": 5.25, "down": 5.1, "dress": 5.01,
    "forward": 3.45, "green": 2.17, "me": 3.55, "move": 3.36, "no": 3.92, "ok": 2.97, "pointing": 2.79,
    "red": 3.8, "shoe": 4.12, "stop": 6.57, "take": 5.92, "that's": 6.75, "the": 6.07, "this": 4.83,
    "up": 7.47, "yellow": 4.14, "yes": 4.35,
}
#: threshold of a silence/filler between two words [nats/frame]: no correctly decoded tuning utterance
#: has one of >= 3 frames, so this is our choice (the leading/trailing silences of the tuning part, room
#: noise, reach 2.4 nats/frame at most; a silence forced over speech, "that is not ok", scores 5-8)
FILLER_MAX_GAP = 2.5
#: offset added to every word threshold [nats/frame]: leave-one-speaker-out cross-validation on the
#: tuning part (``rejection_roc.analyse``: the largest offset whose cross-validated rejection of near-miss
#: and out-of-grammar sentences stays >= 85 %; 0.4 before the re-run with "yes"/"no"); the fifth session's
#: cross-validated choice with test 4 (0.3 / 0.5 / 0.7 searched) kept it
GAP_OFFSET = 0.3
#: tags that must clear the N-best margin (test 3): the motion commands, and the answers to a read-back
#: ("yes" starts the motion read back; "no" cancels it, and a "stop" or "abort" heard as "no" during a
#: motion would not halt the arm). Adding "yes" and "no" was chosen on the tuning part: it removed both
#: of its "stop"/"abort" -> "no" errors for 0.5 points of in-grammar acceptance (docs/shoe.md)
MARGIN_TAGS: frozenset[str] = MOTION_TAGS | {"yes", "no"}
#: N-best margin a motion command needs (``rejection_roc.analyse``: the smallest that removes every wrong
#: motion tag of the tuning part that a margin can remove)
MIN_NBEST_MARGIN = 0.07

#: A per-user policy may skip the read-back confirmation of a motion command only when the recogniser's
#: ``confidence`` is at least this. Rule (tuning part, ROC in docs/shoe.md): the smallest level on a 0.01
#: grid at and above which no out-of-grammar or near-miss sentence and no in-grammar sentence with a
#: wrong tag scored. Such utterances reached 0.996 on the tuning part, so the rule gives 1.0, which the
#: confidence never reaches: with this recogniser the ROC justifies no skipping (with test 4, 2026-12-22:
#: at 0.95, 46.2 % of correct commands but also 18 wrong, near-miss or out-of-grammar utterances of the
#: tuning part's 936 would skip; 39.1 % and 15 of the held-out part's 1,176; fourth session, with the
#: noise floor and test 5: still 1.0, at 0.95 48.5 % / 23 tuning, 40.8 % / 34 held-out).
SKIP_CONFIRMATION_MIN_CONFIDENCE = 1.0

#: Test 4, template matching (:mod:`dressbot.hri.templates`). Fifth session (2026-12-22, docs/shoe.md):
#: chosen with the common offset :data:`GAP_OFFSET` by cross-validation inside the tuning part
#: (``rejection_roc.cross_validated_choice``: leave one accent out / one speaker out, word thresholds
#: refitted on the rest; the highest leave-one-accent-out acceptance whose rejection is no lower than the
#: fourth session's choice in all three evaluations, no wrong motion command): tuning 92.6 % accepted
#: right, 86.7 % near+out rejected, 0 wrong motion commands; leave-one-accent-out 91.9 / 87.1 % (the fourth
#: session's thresholds: 93.1 / 86.0 % on the tuning part, 89.0 / 86.7 % leaving an accent out). Fourth
#: session: veto 0.3, rescue 0.0, excess 0.0, switch 0.15; third: veto 0.1, rescue 0.1, switch 0.2. The
#: template margin of a sentence is the DTW distance of the closest template sentence with another tag
#: minus that sentence's [normalised cepstral distance per frame]. A command the decoder accepted is
#: vetoed when its margin is below ``-TEMPLATE_VETO_MARGIN``:
TEMPLATE_VETO_MARGIN = 0.1
#: a complete sentence the decoder rejected as ambiguous, or as out of grammar by at most
#: ``TEMPLATE_MAX_EXCESS`` [nats/frame] over its word threshold, is accepted when its margin is at least
TEMPLATE_MIN_MARGIN = 0.0
TEMPLATE_MAX_EXCESS = 0.5
#: when the decoder rejected its path (partial, or a complete sentence that failed) and the closest
#: template sentence is another one with at least this margin, that sentence is forced onto the audio
#: (a one-sentence grammar) and accepted if it passes the per-word gap test
TEMPLATE_SWITCH_MARGIN = 0.4


#: Test 5, no motion swap (structural; issue 15: no utterance accepted as a *different* motion command).
#: A motion command (:data:`dressbot.hri.grammar.MOTION_TAGS`) that tests 1-4 accepted is rejected
#: (``"motion_conflict"``) when the evidence also supports another motion command: the decoder's own path
#: (a complete sentence, or a colour/direction word of a partial path) names another one, or a sentence
#: with another motion tag is within ``MOTION_NBEST_MARGIN`` (ln score) of the decoder's best path in its
#: N-best list, or within ``MOTION_TEMPLATE_MARGIN`` (template distance) of the accepted sentence in the
#: template match. The user is asked again; the recogniser never turns one motion into another.
#: Margins chosen on the tuning part with test 4's thresholds (``rejection_roc.GUARD_GRID``; docs/shoe.md,
#: fourth session): the rule took the narrowest, 0 and 0, so the N-best part never fires (test 3's margin
#: to any other tag, 0.07, already covers it) and the template part fires when the templates prefer another
#: motion command at all; the decoder-path part does not depend on a margin
MOTION_NBEST_MARGIN = 0.0
MOTION_TEMPLATE_MARGIN = 0.0
#: Test 5's tie part (:func:`motion_tie`, sixth session): a motion command rescued by test 4 from test 3's
#: "ambiguous" while another motion command is within this ln-score margin of the decoder's best path
#: needs test 4's switch margin. ``rejection_roc.choose_motion_tie_margin`` on the tuning part: the widest
#: margin of 0-0.07 that costs no in-grammar acceptance leaving one accent out (0.02: near+out rejected
#: 86.7 -> 87.5 % on the tuning part, near/out accepted as a motion command 41 -> 37 of 528; at 0.03 the
#: first correct command is lost)
MOTION_TIE_MARGIN = 0.02


def _motion_words(text: str) -> set[str]:
    """Motion tags named by a (possibly partial) path: its sentence's, or its colour/direction words."""
    if text in UTTERANCES:
        return {UTTERANCES[text]} & MOTION_TAGS
    return {w for w in text.split() if w in COLORS or w in DIRECTIONS}


def motion_conflict(tag: str, first: Recognition, match: Any, config: RecognizerConfig,
                    sentence: str) -> str:
    """Test 5: another motion command the evidence supports besides ``tag`` ("" if none; module docstring).

    Args:
        tag: the tag tests 1-4 accepted.
        first: the decoder's decision (its path ``text`` and ``nbest`` list).
        match: the template match of the same audio.
        config: margins.
        sentence: the accepted sentence.
    """
    if tag not in MOTION_TAGS:
        return ""
    for other in sorted(_motion_words(first.text) - {tag}):
        return other
    if first.nbest:
        top = first.nbest[0][1]
        for s, score in first.nbest:
            t = UTTERANCES[s]
            if t in MOTION_TAGS and t != tag and top - score < config.motion_nbest_margin:
                return t
    d0 = match.distance(sentence)
    for s, d in match.distances:
        t = UTTERANCES[s]
        if t in MOTION_TAGS and t != tag and d - d0 < config.motion_template_margin:
            return t
    return ""


def motion_tie(r: Recognition, first: Recognition, config: RecognizerConfig) -> str:
    """Test 5's tie part: a motion command rescued from a decoder tie with another one needs the switch margin.

    Test 3 rejects a motion command as ambiguous when another tag's sentence is within
    ``min_nbest_margin`` of it. When another *motion* command is within ``motion_tie_margin`` (ln score)
    of the decoder's best path, the decoder cannot tell the two motions apart, and a rescue by test 4
    lets the templates alone choose between them -- as in test 4's switch, so it needs the switch's
    margin, ``template_switch_margin``, not the rescue's (sixth session; 0 = off). Returns that motion
    tag, or "".
    """
    if config.motion_tie_margin <= 0.0 or r.decoder_reason != "ambiguous" or r.tag not in MOTION_TAGS:
        return ""
    if not (r.template_margin < config.template_switch_margin) or not first.nbest:
        return ""
    top = first.nbest[0][1]
    for s, score in first.nbest:
        t = UTTERANCES[s]
        if t in MOTION_TAGS and t != r.tag and top - score < config.motion_tie_margin:
            return t
    return ""


def speech_power(x: np.ndarray) -> float:
    """Mean power of the speech frames of ``x`` (25 ms frames every 10 ms above ``floor + 0.35 (peak -
    floor)`` in log energy, floor/peak the 10th/99th percentiles; the templates' speech span rule)."""
    n = 1 + max(0, (x.size - 400) // 160)
    if x.size < 400:
        return float(np.mean(x ** 2)) if x.size else 0.0
    e = np.mean(x[np.arange(400)[None, :] + 160 * np.arange(n)[:, None]] ** 2, axis=1)
    loge = np.log(e + 1e-10)
    lo, hi = np.percentile(loge, 10), np.percentile(loge, 99)
    on = loge > lo + 0.35 * (hi - lo)
    return float(e[on].mean()) if on.any() else float(e.mean())


def skip_confirmation_allowed(confidence: float) -> bool:
    """True if a recognition of ``confidence`` may skip confirmation (see :data:`SKIP_CONFIRMATION_MIN_CONFIDENCE`)."""
    return bool(confidence >= SKIP_CONFIRMATION_MIN_CONFIDENCE)


@dataclass(frozen=True)
class RecognizerConfig:
    """Recogniser parameters.

    Attributes:
        word_max_gap: per-word segment-gap thresholds [nats/frame] (test 2), as ``(word, value)`` pairs;
            the default is :data:`WORD_MAX_GAP`.
        gap_offset: added to every word's threshold [nats/frame] (default :data:`GAP_OFFSET`; larger is
            more lenient; the ROC in docs/shoe.md sweeps it).
        filler_max_gap: threshold of silences/fillers between words (:data:`FILLER_MAX_GAP`).
        min_nbest_margin: N-best score margin a motion command needs over the best sentence with
            another tag (test 3; natural log of pocketsphinx's N-best path score; default
            :data:`MIN_NBEST_MARGIN`).
        nbest: N-best paths read for test 3.
        gap_scale: scale of the confidence's logistic map of the gap excess [nats/frame] (our choice).
        margin_scale: scale of the confidence's logistic map of the N-best margin (our choice).
        min_speech_frames: reject shorter speech (10 ms frames).
        dither_rms: RMS of the deterministic white noise added before decoding [int16 LSB]; the acoustic
            model needs a noise floor (digital silence, as from a synthesiser, breaks the search).
        dither_seed: seed of that noise (fixed, so recognition is deterministic).
        beam: pocketsphinx HMM beam (default of pocketsphinx 5).
        wbeam: pocketsphinx word-exit beam (default of pocketsphinx 5).
        phone_pad_frames: the phone loop decodes only the grammar path's words plus this many 10 ms
            frames on either side (None: the whole utterance). Test 2 reads the phone loop only over the
            words, so the leading and trailing silence was decoded for nothing (issue 15: recognition
            latency); 10 frames (our choice) cut the phone loop's computing time by about a third on
            listener-sized utterances and change segment gaps by at most 0.005 nats/frame
            (docs/shoe.md: same decisions on the evaluation set).
        remove_noise: pocketsphinx's noise removal in the front end (None: the acoustic model's
            feat.params, on); measured in the sixth session (docs/shoe.md).
        cmn: pocketsphinx's cepstral mean normalisation, ``"batch"`` (the utterance's own mean) or
            ``"live"`` (a running estimate; None: the model's, batch).
        pip: pocketsphinx's phone insertion penalty (a probability; 1 = none), for both searches.
        noise_floor_db: white noise this far below the utterance's speech power (:func:`speech_power`)
            added before decoding, so every utterance is heard at most this clean (None: none; the
            templates' :data:`dressbot.hri.templates.NOISE_FLOOR_DB` idea on the decoder's side).
        motion_tie_margin: test 5's tie part (:func:`motion_tie`; default :data:`MOTION_TIE_MARGIN`,
            0 = off).
    """

    word_max_gap: tuple[tuple[str, float], ...] = tuple(WORD_MAX_GAP.items())
    gap_offset: float = GAP_OFFSET
    min_nbest_margin: float = MIN_NBEST_MARGIN
    filler_max_gap: float = FILLER_MAX_GAP
    nbest: int = 40
    gap_scale: float = 0.5
    margin_scale: float = 0.02
    min_speech_frames: int = 10
    dither_rms: float = 30.0
    dither_seed: int = 0
    beam: float = 1e-48
    wbeam: float = 7e-29
    phone_pad_frames: int | None = 10
    remove_noise: bool | None = None
    cmn: str | None = None
    pip: float = 1.0
    noise_floor_db: float | None = None
    templates: bool = True
    template_min_margin: float = TEMPLATE_MIN_MARGIN
    template_veto_margin: float = TEMPLATE_VETO_MARGIN
    template_max_excess: float = TEMPLATE_MAX_EXCESS
    template_switch_margin: float = TEMPLATE_SWITCH_MARGIN
    template_scale: float = 0.05
    motion_guard: bool = True
    motion_nbest_margin: float = MOTION_NBEST_MARGIN
    motion_template_margin: float = MOTION_TEMPLATE_MARGIN
    motion_tie_margin: float = MOTION_TIE_MARGIN


@dataclass(frozen=True)
class Recognition:
    """Result of recognising one utterance.

    Attributes:
        text: the decoded grammar sentence ("" if none).
        tag: its semantic tag when accepted, else None.
        accepted: True if the utterance is a command.
        reason: ``"ok"``, ``"no_speech"``, ``"partial"``, ``"out_of_grammar"`` (test 2),
            ``"ambiguous"`` (test 3), ``"template_disagrees"`` (test 4) or ``"motion_conflict"`` (test 5).
        gap_nats_per_frame: phone-loop minus grammar acoustic score per speech frame over the whole
            utterance [nats/frame] (NaN when not computed; reported, not a test any more).
        duration_s: audio length [s].
        confidence: see the module docstring (0 when no complete sentence was decoded).
        worst_word: the segment with the largest gap over its threshold ("" if none).
        gap_excess_nats_per_frame: that segment's gap minus its threshold [nats/frame] (NaN if none).
        nbest_margin: score margin over the best sentence with another tag (inf when the N-best list has
            none; NaN when not computed).
        runner_up: that sentence ("" if none).
        segment_gaps: (word, gap [nats/frame]) of the segments test 2 looked at.
        template_sentence: the template matcher's closest sentence (test 4; "" when not run).
        template_margin: test 4's margin of the sentence finally judged (NaN when not computed).
        decoder_reason: ``reason`` of tests 1-3 before test 4 revised it.
        nbest: the grammar search's complete sentences of its N-best list with their ln scores, best
            first (each sentence once; empty when not decoded).
    """

    text: str
    tag: str | None
    accepted: bool
    reason: str
    gap_nats_per_frame: float
    duration_s: float
    confidence: float = 0.0
    worst_word: str = ""
    gap_excess_nats_per_frame: float = float("nan")
    nbest_margin: float = float("nan")
    runner_up: str = ""
    segment_gaps: tuple[tuple[str, float], ...] = ()
    template_sentence: str = ""
    template_margin: float = float("nan")
    decoder_reason: str = ""
    nbest: tuple[tuple[str, float], ...] = ()

    def to_json(self) -> dict[str, Any]:
        """JSON object ``{"text", "tag", "accepted", "confidence", "reason", ...}`` (non-finite -> null)."""
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None
        return d


def _ln(p: float) -> float:
    # pocketsphinx's Python API reports densities exp(log score); an underflow to 0 is a very poor fit
    return math.log(p) if p > 0.0 else -745.0


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(-700.0, min(700.0, x))))


def _pocketsphinx() -> Any:
    try:
        import pocketsphinx
    except ModuleNotFoundError:
        raise DressbotError(
            "speech recognition needs the Python package 'pocketsphinx'", hint="run scripts/setup.sh"
        ) from None
    return pocketsphinx


Segment = tuple[str, int, int, float]


def segment_gaps(grammar_segs: list[Segment], phone_segs: list[Segment]) -> list[tuple[str, int, float]]:
    """(word, frames, gap [nats/frame]) of each grammar-path segment of >= 3 frames.

    The gap is the phone loop's acoustic log-likelihood over the segment's frames (each phone's score
    shared uniformly over its frames) minus the segment's own. Alternate pronunciations ``word(2)`` are
    reported as ``word``.
    """
    out = []
    for w, a0, b0, ll in grammar_segs:
        n = b0 - a0 + 1
        if w in ("<s>", "</s>") or n < 3:
            continue
        pl = 0.0
        for pw, a, b, pll in phone_segs:
            overlap = min(b, b0) - max(a, a0) + 1
            if pw not in ("<s>", "</s>") and overlap > 0:
                pl += pll * overlap / (b - a + 1)
        out.append((w.split("(", 1)[0], n, (pl - ll) / n))
    return out


def _is_filler(word: str) -> bool:
    return word in _FILLERS or word.startswith(("+", "["))


SegmentGap = tuple[str, int, float]


def tested_segments(gaps: list[SegmentGap] | tuple[SegmentGap, ...]) -> list[SegmentGap]:
    """The segments test 2 looks at: the words and the silences/fillers *between* them.

    Leading and trailing silence is room noise whatever was said (its gap follows the noise level, not
    the words), so it is not evidence against the sentence.
    """
    idx = [i for i, (w, _n, _g) in enumerate(gaps) if not _is_filler(w)]
    return list(gaps[idx[0]:idx[-1] + 1]) if idx else []


def decide(text: str, gaps: list[tuple[str, int, float]] | tuple[tuple[str, int, float], ...], margin: float,
           config: RecognizerConfig, gap_nats_per_frame: float = float("nan"), duration_s: float = 0.0,
           runner_up: str = "") -> Recognition:
    """Tests 2 and 3 and the confidence for a complete grammar sentence ``text`` (module docstring).

    Args:
        text: the decoded sentence (a key of :data:`dressbot.hri.grammar.UTTERANCES`).
        gaps: :func:`segment_gaps` of its path.
        margin: N-best margin over the best sentence with another tag (inf when there is none).
        config: thresholds.
    """
    tag = UTTERANCES[text]
    thresholds = dict(config.word_max_gap)
    sil_max = thresholds.get("<sil>", config.filler_max_gap)
    worst, excess = "", -math.inf
    gaps = tested_segments(gaps)
    for w, _n, g in gaps:
        e = g - (thresholds.get(w, sil_max) + config.gap_offset)
        if e > excess:
            worst, excess = w, e
    conf = _sigmoid(-excess / config.gap_scale)
    if tag in MARGIN_TAGS and math.isfinite(margin):
        conf = min(conf, _sigmoid((margin - config.min_nbest_margin) / config.margin_scale))
    seg = tuple((w, round(g, 4)) for w, _n, g in gaps)
    common: dict[str, Any] = dict(confidence=conf, worst_word=worst, gap_excess_nats_per_frame=excess,
                                  nbest_margin=margin, runner_up=runner_up, segment_gaps=seg)
    if excess > 0.0:
        return Recognition(text, None, False, "out_of_grammar", gap_nats_per_frame, duration_s, **common)
    if tag in MARGIN_TAGS and margin < config.min_nbest_margin:
        return Recognition(text, None, False, "ambiguous", gap_nats_per_frame, duration_s, **common)
    return Recognition(text, tag, True, "ok", gap_nats_per_frame, duration_s, **common)


def combine(first: Recognition, match: Any, config: RecognizerConfig,
            align: Callable[[str], Recognition] | None = None) -> Recognition:
    """Tests 4 and 5: :func:`template_revision`, then the no-motion-swap guard (:func:`motion_conflict`)."""
    r = template_revision(first, match, config, align)
    if r.accepted and config.motion_guard and r.tag is not None:
        other = motion_conflict(r.tag, first, match, config, r.text) or motion_tie(r, first, config)
        if other:
            return replace(r, tag=None, accepted=False, reason="motion_conflict", runner_up=TAG_TO_TEXT[other],
                           confidence=min(r.confidence, 0.49))
    return r


def template_revision(first: Recognition, match: Any, config: RecognizerConfig,
                      align: Callable[[str], Recognition] | None = None) -> Recognition:
    """Test 4: the decoder's decision ``first`` revised by the template match (module docstring).

    Args:
        first: :func:`decide`'s result, or a ``"partial"``/``"no_speech"`` rejection (text = partial path).
        match: a :class:`dressbot.hri.templates.TemplateMatch` of the same audio.
        config: thresholds.
        align: tests 2 and 3 of a given sentence forced onto the same audio
            (:meth:`SpeechRecognizer.aligned_decision`); None: the template's sentence is never taken
            over the decoder's.
    """
    from dataclasses import replace as _replace

    base = _replace(first, decoder_reason=first.reason, template_sentence=match.best)
    if first.reason == "no_speech":
        return base
    switch = match.best
    if (first.reason == "partial" or (switch != first.text and not first.accepted)) and align is not None:
        m = match.margin(switch)
        if m >= config.template_switch_margin:
            second = align(switch)
            if second.reason != "partial" and second.gap_excess_nats_per_frame <= config.template_max_excess:
                conf = min(_sigmoid(-(second.gap_excess_nats_per_frame - config.template_max_excess)
                                    / config.gap_scale),
                           _sigmoid((m - config.template_switch_margin) / config.template_scale))
                return _replace(second, tag=UTTERANCES[switch], accepted=True, reason="ok", confidence=conf,
                                template_margin=m, template_sentence=switch, decoder_reason=first.reason)
    if first.reason == "partial":
        return base
    m = match.margin(first.text)
    base = _replace(base, template_margin=m)
    if first.accepted:
        conf = min(first.confidence, _sigmoid((m + config.template_veto_margin) / config.template_scale))
        if m < -config.template_veto_margin:
            return _replace(base, tag=None, accepted=False, reason="template_disagrees", confidence=conf)
        return _replace(base, confidence=conf)
    rescuable = first.reason == "ambiguous" or (
        first.reason == "out_of_grammar" and first.gap_excess_nats_per_frame <= config.template_max_excess)
    if rescuable and m >= config.template_min_margin:
        conf = min(_sigmoid(-(first.gap_excess_nats_per_frame - config.template_max_excess) / config.gap_scale),
                   _sigmoid((m - config.template_min_margin) / config.template_scale))
        return _replace(base, tag=UTTERANCES[first.text], accepted=True, reason="ok", confidence=conf)
    return base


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
        # the acoustic model's feat.params set the front end (batch CMN, noise removal on) over any
        # Config value, so a changed front end is a changed copy of that file
        noise = None if self.config.remove_noise is None else ("yes" if self.config.remove_noise else "no")
        changes = {k: v for k, v in (("-remove_noise", noise), ("-cmn", self.config.cmn)) if v is not None}
        paths: list[str] = []
        front_end: dict[str, str] = {}
        if changes:
            lines = [ln for ln in (model / "en-us" / "feat.params").read_text(encoding="utf-8").splitlines()
                     if ln.split(" ", 1)[0] not in changes]
            fd, params_path = tempfile.mkstemp(prefix="dressbot-", suffix=".params")
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write("\n".join(lines + [f"{k} {v}" for k, v in changes.items()]) + "\n")
            paths.append(params_path)
            front_end["featparams"] = params_path
        fd, dict_path = tempfile.mkstemp(prefix="dressbot-", suffix=".dict")
        paths.append(dict_path)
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
                pip=self.config.pip,
                loglevel="FATAL",
                **front_end,
            )
            self._decoder = ps.Decoder(cfg)
        finally:
            for path in paths:
                os.unlink(path)
        self._decoder.add_jsgf_string("grammar", jsgf_grammar())
        # one grammar per sentence, for test 4's forced path (same FSG search, so the same scores)
        self._forced: dict[str, str] = {}
        for i, sentence in enumerate(sorted(UTTERANCES)):
            self._forced[sentence] = f"forced{i}"
            self._decoder.add_jsgf_string(f"forced{i}", f"#JSGF V1.0;\ngrammar f{i};\npublic <s> = {sentence};\n")
        self._decoder.add_allphone_file("phones", str(model / "en-us-phone.lm.bin"))
        self._lock = threading.Lock()

    @staticmethod
    def _grammar_dictionary(cmudict: Path) -> str:
        wanted = set(WORDS)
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

    def _decode(self, pcm: bytes, search: str, nbest: int = 0) -> tuple[str, list[Segment], list[tuple[str, float]]]:
        """(hypothesis, segments, up to ``nbest`` distinct (sentence, ln score) paths) of one search."""
        dec = self._decoder
        dec.activate_search(search)
        # pocketsphinx carries its feature state (cepstral-mean estimate) from one utterance to the next:
        # reset it, so that a result depends on its own audio only, not on what was decoded before
        dec.reinit_feat()
        dec.start_utt()
        dec.process_raw(pcm, full_utt=True)
        dec.end_utt()
        hyp = dec.hyp()
        if hyp is None:
            return "", [], []
        segs = [(s.word, int(s.start_frame), int(s.end_frame), _ln(s.ascore)) for s in dec.seg()]
        paths: list[tuple[str, float]] = []
        if nbest > 0:
            seen = set()
            for h in itertools.islice(dec.nbest(), nbest):
                if h is None:
                    break
                if h.hypstr not in seen:
                    seen.add(h.hypstr)
                    paths.append((str(h.hypstr), _ln(h.score)))
        return str(hyp.hypstr), segs, paths

    def _pcm(self, audio: Audio) -> bytes:
        if audio.rate_hz != RECOGNIZER_RATE_HZ:
            audio = Audio(to_int16(resample(audio.samples.astype(float), audio.rate_hz, RECOGNIZER_RATE_HZ)),
                          RECOGNIZER_RATE_HZ)
        x = audio.samples.astype(np.float64)
        if self.config.dither_rms > 0:
            x = x + np.random.default_rng(self.config.dither_seed).normal(0.0, self.config.dither_rms, x.shape)
        if self.config.noise_floor_db is not None:
            p = speech_power(x)
            x = x + np.random.default_rng(self.config.dither_seed + 1).normal(
                0.0, math.sqrt(p * 10.0 ** (-self.config.noise_floor_db / 10.0)), x.shape)
        return bytes(to_int16(x).astype("<i2").tobytes())

    def recognize(self, audio: Audio) -> Recognition:
        """Recognise one utterance (any sample rate; resampled to 16 kHz): tests 1-3, then test 4."""
        first = self.decoder_decision(audio)
        if not self.config.templates or first.reason == "no_speech":
            return first
        from dressbot.hri.templates import shared_templates

        return combine(first, shared_templates().match(audio), self.config,
                       align=lambda sentence: self.aligned_decision(audio, sentence))

    def aligned_decision(self, audio: Audio, sentence: str) -> Recognition:
        """Test 2 for ``sentence`` forced onto ``audio`` (a one-sentence grammar), N-best margin inf."""
        pcm = self._pcm(audio)
        with self._lock:
            text, segs, _ = self._decode(pcm, self._forced[sentence])
            if text != sentence:  # the forced path did not survive the search
                return Recognition(sentence, None, False, "partial", float("nan"), audio.duration_s)
            phone_segs = self._phone_segments(pcm, segs)
        return decide(sentence, segment_gaps(segs, phone_segs), math.inf, self.config, duration_s=audio.duration_s)

    def _phone_segments(self, pcm: bytes, segs: list[Segment]) -> list[Segment]:
        """Phone-loop segments over the words of ``segs`` (+ ``phone_pad_frames``), in utterance frames."""
        words = [sg for sg in segs if sg[0] not in _FILLERS and not sg[0].startswith("+")]
        if not words:
            return []
        f0, f1 = words[0][1], words[-1][2]
        a = 0
        if self.config.phone_pad_frames is not None:
            a = max(0, f0 - self.config.phone_pad_frames)
            b = f1 + self.config.phone_pad_frames + 1
            n_per_frame = 2 * round(RECOGNIZER_RATE_HZ / FRAMES_PER_S)  # int16 bytes per 10 ms frame
            _, phone_segs, _ = self._decode(pcm[a * n_per_frame:b * n_per_frame], "phones")
        else:
            _, phone_segs, _ = self._decode(pcm, "phones")
        return [(w, s0 + a, s1 + a, ll) for w, s0, s1, ll in phone_segs]

    def decoder_decision(self, audio: Audio) -> Recognition:
        """Tests 1-3 only (the decoder's own evidence)."""
        dur = audio.duration_s
        pcm = self._pcm(audio)
        cfg = self.config
        with self._lock:
            text, segs, paths = self._decode(pcm, "grammar", nbest=cfg.nbest)
            words = [s for s in segs if s[0] not in _FILLERS and not s[0].startswith("+")]
            if not words:
                return Recognition("", None, False, "no_speech", float("nan"), dur)
            f0, f1 = words[0][1], words[-1][2]
            n_frames = f1 - f0 + 1
            if n_frames < cfg.min_speech_frames:
                return Recognition(text, None, False, "no_speech", float("nan"), dur)
            if text not in UTTERANCES:
                return Recognition(text, None, False, "partial", float("nan"), dur)
            phone_segs = self._phone_segments(pcm, segs)
        gaps = segment_gaps(segs, phone_segs)
        phone_ll = sum(ll * max(0, min(b, f1) - max(a, f0) + 1) / (b - a + 1)
                       for w, a, b, ll in phone_segs if w not in ("<s>", "</s>"))
        gap = (phone_ll - sum(s[3] for s in words)) / n_frames
        margin, runner_up = math.inf, ""
        for sentence, score in paths[1:]:
            if sentence in UTTERANCES and UTTERANCES[sentence] != UTTERANCES[text]:
                margin, runner_up = paths[0][1] - score, sentence
                break
        nbest = tuple((sentence, round(score, 4)) for sentence, score in paths if sentence in UTTERANCES)
        r = decide(text, gaps, margin, cfg, gap_nats_per_frame=gap, duration_s=dur, runner_up=runner_up)
        return replace(r, nbest=nbest)

    def best_sentence(self, audio: Audio) -> str:
        """The grammar search's best path alone, without any rejection test ("" if none)."""
        pcm = self._pcm(audio)
        with self._lock:
            return self._decode(pcm, "grammar")[0]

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

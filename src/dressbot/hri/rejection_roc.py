"""Evaluation set, threshold fit and ROC of the recogniser's rejection (seed 002, §II-C1; issue 15).

The evaluation set is two TOML files in ``dressbot/hri/data``: ``speech_eval_tuning.toml`` (every
threshold of :mod:`dressbot.hri.speech` is fitted here) and ``speech_eval_heldout.toml`` (other espeak-ng
accents and variants, other rates and pitches, six extra near-miss and four extra out-of-grammar
sentences; only reported). Each sentence is synthesised once per speaker (cached by content hash under
``out/cache/speech``, never committed) and heard clean and with white noise at each stated SNR.

Fit (tuning part only, rule fixed before the held-out part was decoded):

- :data:`dressbot.hri.speech.WORD_MAX_GAP`: per word (and per silence between words), the largest
  segment gap over the in-grammar utterances decoded to their own sentence, rounded up to 0.01;
- a common offset added to all word thresholds, by leave-one-speaker-out cross-validation on the
  tuning part (:func:`analyse`), and the N-best margin of motion commands: the smallest on a 0.01 grid
  with no wrong motion tag accepted;
- test 4's thresholds (template veto, rescue and switch margins, rescue excess) and test 5's margins
  (always on): over :data:`TEMPLATE_GRID` x :data:`GUARD_GRID` with the decoder's thresholds above
  (:func:`analyse`);
- fifth session: the common offset and test 4's thresholds re-chosen over :data:`CV_GAP_OFFSETS` x
  :data:`TEMPLATE_GRID` by leave-one-accent-out and leave-one-speaker-out cross-validation inside the
  tuning part (:func:`cross_validated_choice`; rejection no lower than the choice above);
- sixth session: test 5's tie margin, the widest on :data:`TIE_GRID` that costs no leave-one-accent-out
  acceptance (:func:`choose_motion_tie_margin`);
- :data:`dressbot.hri.speech.SKIP_CONFIRMATION_MIN_CONFIDENCE`: the smallest confidence on a 0.01 grid at
  and above which no out-of-grammar, near-miss or wrong-tag utterance scored.

Scores are kept per utterance (segment gaps, N-best margin, the template distances of every sentence, and
the gaps of the templates' sentence forced onto the audio when it is not the decoder's path), so the
decision is re-applied offline with :func:`dressbot.hri.speech.decide` and
:func:`dressbot.hri.speech.combine` for any thresholds (the ROC sweeps a common offset of all word
thresholds). Run: ``dressbot hri roc --out out/shoe/rejection_roc.json`` (collection ~10 min, analysis
~5-10 min on 2 cores).
"""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import InputError
from dressbot.core.io import save_numpy_atomic
from dressbot.hri.grammar import MOTION_TAGS, TAGS, UTTERANCES

SPLITS = ("tuning", "heldout")
CACHE_DIR = Path("out/cache/speech")
GAP_OFFSETS = np.round(np.arange(-1.5, 2.0001, 0.25), 3)
CONFIDENCE_GRID = np.round(np.arange(0.5, 1.0001, 0.01), 3)
#: test 4's thresholds searched on the tuning part: (veto, rescue margin, rescue gap excess [nats/frame],
#: switch margin); inf switches a rule off
TEMPLATE_GRID: tuple[tuple[float, float, float, float], ...] = tuple(
    (v, m, e, s) for v in (math.inf, 0.3, 0.2, 0.1, 0.0) for m in (0.0, 0.1, 0.2, 0.4) for e in (0.0, 0.5)
    for s in (0.1, 0.15, 0.2, 0.3, 0.4, 0.6, math.inf))
#: test 5's margins searched with each of test 4's configurations: (N-best ln-score margin, template
#: distance margin) of another motion command. Test 5 itself is always on (a structural guarantee, not a
#: tuned option): at (0, 0) it still rejects a motion command when the decoder's own path names another
#: one or the templates prefer another one (None: off, reported for comparison only, never chosen)
GUARD_GRID: tuple[tuple[float, float], ...] = tuple((n, t) for n in (0.0, 0.07) for t in (0.0, 0.05, 0.1))
#: common word-threshold offsets [nats/frame] searched with :data:`TEMPLATE_GRID` in the fifth session's
#: cross-validated stage (:func:`cross_validated_choice`)
CV_GAP_OFFSETS: tuple[float, ...] = (0.3, 0.5, 0.7)
#: test 5's tie margins [ln score] searched in the sixth session (:func:`choose_motion_tie_margin`): from
#: off to test 3's own margin (0.07), where every ambiguous motion rescue would need the switch margin
TIE_GRID: tuple[float, ...] = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07)


@dataclass(frozen=True)
class EvalSet:
    """One part of the evaluation set.

    Attributes:
        split: ``"tuning"`` or ``"heldout"``.
        snr_db: white-noise SNRs [dB]; ``inf`` = clean.
        speakers: (voice, rate [words/min], pitch 0-99) per speaker.
        items: (sentence, expected tag or "reject", group "in"/"near"/"out").
    """

    split: str
    snr_db: tuple[float, ...]
    speakers: tuple[tuple[str, int, int], ...]
    items: tuple[tuple[str, str, str], ...]


def load_eval_set(split: str) -> EvalSet:
    """Read ``speech_eval_<split>.toml`` (bad content -> :class:`InputError` naming the field)."""
    if split not in SPLITS:
        raise InputError(f"speech eval: unknown split {split!r}; valid: {', '.join(SPLITS)}")
    name = f"speech_eval_{split}.toml"
    d = tomllib.loads(resources.files("dressbot.hri").joinpath("data", name).read_text(encoding="utf-8"))
    try:
        speakers = tuple((str(s["voice"]), int(s["rate_wpm"]), int(s["pitch"])) for s in d["speakers"])
        snrs = tuple(float(x) for x in d["snr_db"])
        items = []
        for block in d["sentence"]:
            group = str(block["group"])
            if group not in ("in", "near", "out"):
                raise InputError(f"{name}: sentence.group must be in/near/out (got {group!r})")
            for text, expect in block["items"]:
                if expect != "reject" and expect not in TAGS:
                    raise InputError(f"{name}: sentence.items: unknown tag {expect!r} for {text!r}")
                if (group == "in") != (expect != "reject") or (group == "in" and UTTERANCES.get(text) != expect):
                    raise InputError(f"{name}: sentence.items: {text!r} -> {expect!r} does not match group {group!r}")
                items.append((str(text), str(expect), group))
    except KeyError as exc:
        raise InputError(f"{name}: missing field {exc.args[0]!r}") from None
    return EvalSet(split, snrs, speakers, tuple(items))


def _espeak_version() -> str:
    try:
        return subprocess.run(["espeak-ng", "--version"], capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def cached_synthesis(text: str, voice: str, rate_wpm: int, pitch: int, cache_dir: Path = CACHE_DIR) -> Any:
    """espeak-ng audio of ``text``, cached as ``<sha256>.npy`` of (text, voice, rate, pitch, espeak-ng version)."""
    from dressbot.hri.audio import RECOGNIZER_RATE_HZ, Audio
    from dressbot.hri.tts import synthesize

    key = hashlib.sha256(json.dumps([text, voice, rate_wpm, pitch, _espeak_version()]).encode()).hexdigest()
    path = Path(cache_dir) / f"{key}.npy"
    if path.exists():
        return Audio(np.load(path).astype(np.int16), RECOGNIZER_RATE_HZ)
    a = synthesize(text, voice=voice, rate_wpm=rate_wpm, pitch=pitch)
    save_numpy_atomic(path, a.samples)  # study workers may synthesise the same entry at once
    return a


def _speaker_records(args: tuple[str, int] | tuple[str, int, Any]) -> list[dict[str, Any]]:
    from dressbot.core.rng import substream
    from dressbot.hri.audio import add_noise
    from dressbot.hri.speech import SpeechRecognizer

    split, k = args[0], args[1]
    config = args[2] if len(args) > 2 else None
    ev = load_eval_set(split)
    voice, rate, pitch = ev.speakers[k]
    from dressbot.hri.templates import shared_templates

    rec = SpeechRecognizer(config)
    templates = shared_templates()
    out = []
    for text, expect, group in ev.items:
        clean = cached_synthesis(text, voice, rate, pitch)
        for snr in ev.snr_db:
            audio = clean if math.isinf(snr) else add_noise(clean, snr, substream(k, f"{split}|{text}|{snr}"))
            r = rec.decoder_decision(audio)
            match = templates.match(audio)
            # test 4's forced alignment of the template's sentence, whenever it is not the decoder's path
            # (kept for every threshold the ROC may replay, whatever the decoder decided)
            aligned = None
            if r.reason != "no_speech" and match.best != r.text:
                a = rec.aligned_decision(audio, match.best)
                aligned = [list(x) for x in a.segment_gaps] if a.reason != "partial" else None
            out.append({"template_distances": [list(x) for x in match.distances], "aligned_gaps": aligned,
                        "split": split, "voice": voice, "rate_wpm": rate, "pitch": pitch, "snr_db": snr,
                        "text": text, "expect": expect, "group": group, "decoded": r.text, "reason": r.reason,
                        "complete": r.text in UTTERANCES, "segment_gaps": [list(x) for x in r.segment_gaps],
                        "nbest_margin": r.nbest_margin, "runner_up": r.runner_up, "nbest": [list(x) for x in r.nbest],
                        "confidence": r.confidence,
                        "tag": r.tag})
    return out


def collect(split: str, workers: int = 2, config: Any = None) -> list[dict[str, Any]]:
    """Recognise every utterance of one part with ``config`` (default: the recogniser's); one record each."""
    ev = load_eval_set(split)
    with ProcessPoolExecutor(workers) as ex:
        return [r for recs in ex.map(_speaker_records, [(split, k, config) for k in range(len(ev.speakers))])
                for r in recs]


def _decision(r: dict[str, Any], config: Any) -> tuple[bool, str | None, float]:
    """(accepted, tag, confidence) of a record under ``config`` (None tag when rejected); tests 1-4."""
    from dressbot.hri.speech import Recognition, combine, decide
    from dressbot.hri.templates import TemplateMatch

    if r.get("reason") == "no_speech":
        return False, None, 0.0
    # the decoder's decision and the template match are memoised in the record (a grid search replays
    # one record under thousands of configurations; tests 1-3 depend on these fields of it only)
    memo = r.setdefault("_memo", {})
    key = (config.word_max_gap, config.gap_offset, config.filler_max_gap, config.min_nbest_margin,
           config.gap_scale, config.margin_scale)
    first = memo.get(key)
    if first is None:
        if not r["complete"]:
            first = Recognition(r["decoded"], None, False, "partial", math.nan, 0.0)
        else:
            margin = r["nbest_margin"] if r["nbest_margin"] is not None else math.inf
            first = decide(r["decoded"], [(w, 3, g) for w, g in r["segment_gaps"]], margin, config)
            first = replace(first, nbest=tuple((str(s), float(x)) for s, x in r.get("nbest", ())))
        memo[key] = first
    if not config.templates or "template_distances" not in r:
        return first.accepted, first.tag, first.confidence
    match = memo.get("match")
    if match is None:
        match = memo["match"] = TemplateMatch(tuple((str(s), float(d)) for s, d in r["template_distances"]))

    def align(sentence: str) -> Recognition:
        if r["aligned_gaps"] is None:
            return Recognition(sentence, None, False, "partial", math.nan, 0.0)
        return decide(sentence, [(w, 3, g) for w, g in r["aligned_gaps"]], math.inf, config)

    d = combine(first, match, config, align=align)
    return d.accepted, d.tag, d.confidence


def fit_word_thresholds(tuning: list[dict[str, Any]]) -> dict[str, float]:
    """Per word (and ``<sil>``): the largest gap over in-grammar utterances decoded to their own sentence."""
    from dressbot.hri.speech import tested_segments

    best: dict[str, float] = {}
    for r in tuning:
        if r["group"] == "in" and r["complete"] and UTTERANCES[r["decoded"]] == r["expect"]:
            for w, _n, g in tested_segments([(w, 3, g) for w, g in r["segment_gaps"]]):
                best[w] = max(best.get(w, -math.inf), g)
    return {w: math.ceil(g * 100.0) / 100.0 for w, g in sorted(best.items())}


def rates(recs: list[dict[str, Any]], config: Any) -> dict[str, Any]:
    """Accepted-with-right-tag (in-grammar), rejected (near-miss, out-of-grammar), wrong tags."""
    dec = [(r, *_decision(r, config)) for r in recs]
    ins = [(r, a, t) for r, a, t, _ in dec if r["group"] == "in"]

    def frac(xs: list[bool]) -> float:
        return float(np.mean(xs)) if xs else float("nan")

    wrong = [(r["voice"], r["snr_db"], r["text"], t) for r, a, t in ins if a and t != r["expect"]]
    return {
        "n_in": len(ins),
        "accepted_right": frac([a and t == r["expect"] for r, a, t in ins]),
        "rejected_near": frac([not a for r, a, _t, _c in dec if r["group"] == "near"]),
        "rejected_out": frac([not a for r, a, _t, _c in dec if r["group"] == "out"]),
        "rejected_near_out": frac([not a for r, a, _t, _c in dec if r["group"] != "in"]),
        "wrong_tag": len(wrong),
        "wrong_motion": sum(1 for *_x, t in wrong if t in MOTION_TAGS),
        "stop_abort_accepted": frac([a and t == r["expect"] for r, a, t in ins if r["expect"] in ("stop", "abort")]),
        "accepted_as_motion_near_out": sum(1 for r, a, t, _c in dec if r["group"] != "in" and a and t in MOTION_TAGS),
        "wrong_examples": wrong[:10],
    }


def _bad_confidences(recs: list[dict[str, Any]], config: Any) -> tuple[list[float], list[float]]:
    good: list[float] = []
    bad: list[float] = []
    for r in recs:
        a, t, c = _decision(r, config)
        decoded_right = r["complete"] and UTTERANCES[r["decoded"]] == r["expect"]
        right = r["group"] == "in" and (t == r["expect"] if a else decoded_right)
        (good if right else bad).append(c)
    return good, bad


def _cv_rates(tuning: list[dict[str, Any]], offset: float, margin: float) -> dict[str, float]:
    """Leave-one-speaker-out rates on the tuning part: each speaker judged by thresholds fitted on the others."""
    from dressbot.hri.speech import RecognizerConfig

    voices = sorted({r["voice"] for r in tuning})
    acc, rej, wrong_motion = [], [], 0
    for v in voices:
        train = [r for r in tuning if r["voice"] != v]
        test = [r for r in tuning if r["voice"] == v]
        cfg = RecognizerConfig(word_max_gap=tuple(fit_word_thresholds(train).items()), gap_offset=offset,
                               min_nbest_margin=margin, templates=False)
        r = rates(test, cfg)
        acc.append(r["accepted_right"])
        rej.append(r["rejected_near_out"])
        wrong_motion += r["wrong_motion"]
    return {"accepted_right": float(np.mean(acc)), "rejected_near_out": float(np.mean(rej)),
            "wrong_motion": wrong_motion}


def accent(voice: str) -> str:
    """The espeak-ng language/accent of a speaker's voice (``"en-gb-scotland+m4"`` -> ``"en-gb-scotland"``)."""
    return voice.split("+", 1)[0]


def cross_validated_rates(tuning: list[dict[str, Any]], config: Any, by: str) -> dict[str, Any]:
    """Rates of ``config`` on the tuning part with each group of speakers left out in turn.

    ``by`` is ``"accent"`` (leave one accent out: 5 folds; the held-out part's speakers have accents the
    tuning part does not) or ``"voice"`` (leave one speaker out: 8 folds). The word thresholds are refitted
    on the other folds (:func:`fit_word_thresholds`), every other threshold is ``config``'s; the left-out
    folds' counts are summed.
    """
    key = accent if by == "accent" else (lambda v: v)
    groups = sorted({key(r["voice"]) for r in tuning})
    n_in = n_right = n_no = n_rej = wrong = wrong_motion = 0
    for g in groups:
        train = [r for r in tuning if key(r["voice"]) != g]
        test = [r for r in tuning if key(r["voice"]) == g]
        q = rates(test, replace(config, word_max_gap=tuple(fit_word_thresholds(train).items())))
        k_in = q["n_in"]
        k_no = len(test) - k_in
        n_in += k_in
        n_no += k_no
        n_right += round(q["accepted_right"] * k_in) if k_in else 0
        n_rej += round(q["rejected_near_out"] * k_no) if k_no else 0
        wrong += q["wrong_tag"]
        wrong_motion += q["wrong_motion"]
    return {"accepted_right": n_right / n_in, "rejected_near_out": n_rej / n_no, "wrong_tag": wrong,
            "wrong_motion": wrong_motion}


def cross_validated_choice(tuning: list[dict[str, Any]], reference: Any) -> tuple[Any, list[dict[str, Any]]]:
    """Fifth session: the word-threshold offset and test 4's thresholds chosen by cross-validation.

    The fourth session's rule chose on the whole tuning part, whose accents the template voices and the
    word thresholds were fitted to (tuning 93.1 % accepted right, held-out 80.1 %). Here every
    configuration of :data:`CV_GAP_OFFSETS` x :data:`TEMPLATE_GRID` (test 5's margins as ``reference``'s)
    is judged on the whole tuning part, leaving one accent out and leaving one speaker out
    (:func:`cross_validated_rates`). Admissible: no wrong motion command in any of the three, and a
    rejection of near-miss and out-of-grammar sentences in each at least ``reference``'s (the
    configuration of the fourth session's rule: rejection is not traded for acceptance). Chosen: the
    highest leave-one-accent-out acceptance with the right tag; ties: the higher leave-one-accent-out
    rejection, then the fewer near-miss/out-of-grammar utterances accepted as a motion command on the
    whole tuning part, then the smaller change from ``reference``. Returns (config, table).
    """
    def judge(c: Any) -> dict[str, Any]:
        full = rates(tuning, c)
        return {"full": {k: v for k, v in full.items() if k != "wrong_examples"},
                "accent_out": cross_validated_rates(tuning, c, "accent"),
                "voice_out": cross_validated_rates(tuning, c, "voice")}

    ref = judge(reference)
    table = []
    for offset in CV_GAP_OFFSETS:
        for veto, mu, excess, switch in TEMPLATE_GRID:
            c = replace(reference, gap_offset=offset, template_veto_margin=veto, template_min_margin=mu,
                        template_max_excess=excess, template_switch_margin=switch)
            j = judge(c)
            ok = all(j[p]["wrong_motion"] == 0 and j[p]["rejected_near_out"] >= ref[p]["rejected_near_out"] - 1e-12
                     for p in ("full", "accent_out", "voice_out"))
            change = sum(a != b for a, b in ((offset, reference.gap_offset), (veto, reference.template_veto_margin),
                                             (mu, reference.template_min_margin),
                                             (excess, reference.template_max_excess),
                                             (switch, reference.template_switch_margin)))
            table.append({"gap_offset": offset, "veto": veto, "min_margin": mu, "max_excess": excess,
                          "switch": switch, "admissible": ok, "changed": change, **j})
    ok_rows = [t for t in table if t["admissible"]]
    if not ok_rows:
        return reference, table
    best = max(ok_rows, key=lambda t: (t["accent_out"]["accepted_right"], t["accent_out"]["rejected_near_out"],
                                       -t["full"]["accepted_as_motion_near_out"], -t["changed"]))
    return replace(reference, gap_offset=best["gap_offset"], template_veto_margin=best["veto"],
                   template_min_margin=best["min_margin"], template_max_excess=best["max_excess"],
                   template_switch_margin=best["switch"]), table


def choose_motion_tie_margin(tuning: list[dict[str, Any]], config: Any) -> tuple[float, list[dict[str, Any]]]:
    """Sixth session: test 5's tie margin (:func:`dressbot.hri.speech.motion_tie`), the widest that costs nothing.

    Over :data:`TIE_GRID`, each margin is judged leaving one accent out of the tuning part
    (:func:`cross_validated_rates`). Chosen: the largest margin whose leave-one-accent-out acceptance of
    in-grammar commands with the right tag equals the acceptance without the tie part (0), with no
    wrong motion command on the whole part. The tie part only ever rejects, so it can only add
    rejection; the rule takes every bit of it that costs no correct command. Returns (margin, table).
    """
    table: list[dict[str, Any]] = []
    for m in TIE_GRID:
        c = replace(config, motion_tie_margin=m)
        full = rates(tuning, c)
        table.append({"motion_tie_margin": m, "full": {k: v for k, v in full.items() if k != "wrong_examples"},
                      "accent_out": cross_validated_rates(tuning, c, "accent")})
    free = [t for t in table if t["accent_out"]["accepted_right"] >= table[0]["accent_out"]["accepted_right"] - 1e-12
            and t["full"]["wrong_motion"] == 0]
    return (max(float(t["motion_tie_margin"]) for t in free) if free else 0.0), table


def analyse(tuning: list[dict[str, Any]], heldout: list[dict[str, Any]]) -> dict[str, Any]:
    """Fit on the tuning part, report both parts (by SNR), ROC over a common threshold offset.

    The word thresholds are the tuning maxima; a common offset guards against their over-fit (a maximum
    over ~50 utterances per word is exceeded by new speakers). It is chosen by leave-one-speaker-out
    cross-validation on the tuning part: the largest offset on a 0.1 grid whose cross-validated rejection
    of near-miss and out-of-grammar sentences is >= 85 % (the 80 % target plus 5 points) with no more
    wrong motion commands than at offset 0; the N-best margin at each offset is the smallest (0.01
    grid) that removes every wrong motion command of the whole tuning part that a margin can remove.

    Test 4's thresholds (template veto, rescue and switch margins, rescue gap excess) are then chosen on
    the tuning part over :data:`TEMPLATE_GRID`: the configuration with the highest acceptance of
    in-grammar commands with the right tag among those with >= 85 % of near-miss and out-of-grammar
    sentences rejected, no wrong motion command and no more wrong tags than the decoder alone (ties: the
    higher rejection). The templates' voices are none of the tuning speakers, so no cross-validation is
    needed for them to be unseen. Test 5 is searched with them (:data:`GUARD_GRID`) and is always on
    (configurations without it are kept in ``template_grid`` for comparison, never chosen); ties then go
    to the wider test 5 margins.

    Fifth session: that choice is the reference of :func:`cross_validated_choice`, which re-chooses the
    common offset and test 4's thresholds by leaving accents and speakers out of the tuning part.
    """
    from dressbot.hri.speech import RecognizerConfig

    # the fourth and fifth sessions' rules ran without test 5's tie part (sixth session): it is chosen last
    base = RecognizerConfig(word_max_gap=tuple(fit_word_thresholds(tuning).items()), templates=False,
                            motion_tie_margin=0.0)
    margins = np.round(np.arange(0.0, 0.2001, 0.01), 3)

    def margin_at(offset: float) -> float:
        # a wrong tag with no other-tag sentence in the N-best list cannot be removed by any margin: the
        # smallest margin that removes every wrong motion command a margin can remove
        wrong = [rates(tuning, replace(base, gap_offset=offset, min_nbest_margin=float(m)))["wrong_motion"]
                 for m in margins]
        return float(margins[wrong.index(min(wrong))])

    cv = []
    for o in np.round(np.arange(0.0, 1.5001, 0.1), 3):
        m = margin_at(float(o))
        cv.append({"gap_offset": float(o), "min_nbest_margin": m, **_cv_rates(tuning, float(o), m)})
    ok_cv = [c for c in cv if c["rejected_near_out"] >= 0.85 and c["wrong_motion"] <= cv[0]["wrong_motion"]]
    pick = max(ok_cv, key=lambda c: c["gap_offset"]) if ok_cv else cv[0]
    dec_cfg = replace(base, gap_offset=pick["gap_offset"], min_nbest_margin=pick["min_nbest_margin"])
    dec_rates = rates(tuning, dec_cfg)
    grid = []
    for veto, mu, excess, switch in TEMPLATE_GRID:
        for guard in (None, *GUARD_GRID):
            c = replace(dec_cfg, templates=True, template_veto_margin=veto, template_min_margin=mu,
                        template_max_excess=excess, template_switch_margin=switch, motion_guard=guard is not None,
                        motion_nbest_margin=guard[0] if guard else 0.0,
                        motion_template_margin=guard[1] if guard else 0.0)
            q = rates(tuning, c)
            grid.append({"veto": veto, "min_margin": mu, "max_excess": excess, "switch": switch, "guard": guard,
                         **{k: v for k, v in q.items() if k != "wrong_examples"}})
    ok_t = [g for g in grid if g["rejected_near_out"] >= 0.85 and g["wrong_motion"] == 0
            and g["wrong_tag"] <= dec_rates["wrong_tag"] and g["guard"] is not None]
    # ties: the higher rejection, then the wider guard (the safer of equals)
    best = max(ok_t, key=lambda g: (g["accepted_right"], g["rejected_near_out"], g["guard"])) if ok_t else None
    cfg = dec_cfg if best is None else replace(
        dec_cfg, templates=True, template_veto_margin=best["veto"], template_min_margin=best["min_margin"],
        template_max_excess=best["max_excess"], template_switch_margin=best["switch"],
        motion_guard=best["guard"] is not None, motion_nbest_margin=best["guard"][0] if best["guard"] else 0.0,
        motion_template_margin=best["guard"][1] if best["guard"] else 0.0)
    # fifth session: the offset and test 4 re-chosen by cross-validation, rejection no lower than cfg4's
    cfg4 = cfg
    cfg, cv_table = cross_validated_choice(tuning, cfg4)
    cfg5 = cfg
    # sixth session: test 5's tie part on top of that choice
    tie_margin, tie_table = choose_motion_tie_margin(tuning, cfg5)
    cfg = replace(cfg5, motion_tie_margin=tie_margin)
    cv_rank = sorted((t for t in cv_table if t["admissible"]), reverse=True,
                     key=lambda t: (t["accent_out"]["accepted_right"], t["accent_out"]["rejected_near_out"],
                                    -t["full"]["accepted_as_motion_near_out"], -t["changed"]))
    _good_t, bad_t = _bad_confidences(tuning, cfg)
    skip = next((float(c) for c in CONFIDENCE_GRID if not any(b >= c for b in bad_t)), 1.0)
    out: dict[str, Any] = {
        "word_max_gap": dict(cfg.word_max_gap), "gap_offset": cfg.gap_offset, "min_nbest_margin": cfg.min_nbest_margin,
        "cross_validation": cv, "skip_confirmation_min_confidence": skip,
        "templates": cfg.templates, "template_veto_margin": cfg.template_veto_margin,
        "template_min_margin": cfg.template_min_margin, "template_max_excess": cfg.template_max_excess,
        "template_switch_margin": cfg.template_switch_margin, "template_grid": grid,
        "motion_guard": cfg.motion_guard, "motion_nbest_margin": cfg.motion_nbest_margin,
        "motion_template_margin": cfg.motion_template_margin,
        "max_bad_confidence_tuning": max(bad_t, default=0.0),
        "fourth_session_rule": {"gap_offset": cfg4.gap_offset, "template_veto_margin": cfg4.template_veto_margin,
                                "template_min_margin": cfg4.template_min_margin,
                                "template_max_excess": cfg4.template_max_excess,
                                "template_switch_margin": cfg4.template_switch_margin,
                                "cross_validated": {by: cross_validated_rates(tuning, cfg4, by)
                                                    for by in ("accent", "voice")}},
        "cross_validated_choice": {"admissible": len(cv_rank), "of": len(cv_table), "best": cv_rank[:20]},
        "motion_tie_margin": cfg.motion_tie_margin, "motion_tie_table": tie_table,
    }
    for name, recs in (("tuning", tuning), ("heldout", heldout)):
        snrs = sorted({r["snr_db"] for r in recs}, reverse=True)
        part: dict[str, Any] = {"all": rates(recs, cfg), "decoder_only": rates(recs, dec_cfg),
                                "fourth_session_rule": rates(recs, cfg4), "fifth_session_rule": rates(recs, cfg5)}
        for snr in snrs:
            part[f"snr_{snr:g}"] = rates([r for r in recs if r["snr_db"] == snr], cfg)
        good, bad = _bad_confidences(recs, cfg)
        part["skip_confirmation"] = {"correct_at_or_above": float(np.mean([g >= skip for g in good])) if good else 0.0,
                                     "bad_at_or_above": int(sum(b >= skip for b in bad))}
        part["confidence_roc"] = [{"min_confidence": float(c),
                                   "correct_kept": float(np.mean([g >= c for g in good])) if good else 0.0,
                                   "bad_above": int(sum(b >= c for b in bad))} for c in CONFIDENCE_GRID[::5]]
        part["offset_roc"] = []
        for o in GAP_OFFSETS:
            r = rates(recs, replace(cfg, gap_offset=float(o)))
            part["offset_roc"].append({"gap_offset": float(o), **{k: v for k, v in r.items() if k != "wrong_examples"}})
        out[name] = part
    return out


def run(out: Path, workers: int = 2, records: Path | None = None) -> dict[str, Any]:
    """Collect both parts (or reuse ``records``, a JSON {split: [records]}), analyse, write ``out``."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if records is not None:
        recs = json.loads(Path(records).read_text(encoding="utf-8"))
    else:
        recs = {split: collect(split, workers) for split in SPLITS}
        out.with_suffix(".records.json").write_text(json.dumps(recs), encoding="utf-8")
    res = analyse(recs["tuning"], recs["heldout"])
    out.write_text(json.dumps(res, indent=1), encoding="utf-8")
    return res

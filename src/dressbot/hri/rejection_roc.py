"""ROC of out-of-grammar rejection on held-out synthesised phrases (seed 002, §II-C1).

Two disjoint sets, each of 6 espeak-ng voices that neither the tests nor the study's participants use,
at 20 dB white-noise SNR:

- *selection*: the operating point of the near-miss margin is chosen here;
- *evaluation*: the false accept / false reject rates before (phone loop only) and after (phone loop +
  near-miss grammar at the chosen margin) are reported here.

Each set has the 15 Table II sentences (in-grammar), 12 near-grammar phrases and 6 far phrases; the
near-grammar phrases of the two sets differ, and some of the evaluation set's are not in the near-miss
grammar at all (``"take the violet shoe"``, ``"take those shoes"``). The rule for the operating point was
fixed before any measurement: the strictest margin whose in-grammar false-reject rate on the selection
set is at most 2 percentage points above the phone-loop-only recogniser's.

Run: ``dressbot hri roc --out out/shoe/rejection_roc.json`` (about 3 minutes on 2
cores).
"""

from __future__ import annotations

import json
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.hri.grammar import UTTERANCES

SNR_DB = 20.0
VOICES = {
    "selection": ("en-us+m1", "en-gb+m4", "en-029+f2", "en-gb-scotland+m2", "en-us-nyc+f4", "en-gb-x-rp+f3"),
    "evaluation": ("en-us+m2", "en-gb+f4", "en-029+m3", "en-gb-scotland+f2", "en-us-nyc+m4", "en-gb-x-gbclan+f3"),
}
NEAR = {
    "selection": ("take the purple shoe", "take the black shoe", "move it", "move left", "start",
                  "take the shoe", "take that sock", "dress up", "stop it", "that's all", "calibrate",
                  "pick the shoe"),
    "evaluation": ("take the pink shoe", "take the orange shoe", "move right", "move away", "begin again",
                   "take this sock", "give the shoe", "address me", "take the violet shoe", "move closer",
                   "take those shoes", "that's not ok"),
}
FAR = {
    "selection": ("hello", "what time is it", "good morning robot", "i like coffee", "open the window",
                  "turn on the light"),
    "evaluation": ("thank you very much", "how are you", "where is my phone", "play some music",
                   "close the door", "it is cold today"),
}
#: allowed rise of the in-grammar false-reject rate over the phone-loop-only recogniser (fixed beforehand)
MAX_FR_RISE = 0.02
MARGINS = np.round(np.arange(-4.0, 4.0001, 0.05), 3)


def _voice_records(args: tuple[str, str, int]) -> list[dict[str, Any]]:
    from dressbot.core.rng import substream
    from dressbot.hri.audio import add_noise
    from dressbot.hri.speech import RecognizerConfig, SpeechRecognizer
    from dressbot.hri.tts import synthesize

    split, voice, k = args
    rec = SpeechRecognizer(replace(RecognizerConfig(), max_near_margin_nats_per_frame=math.inf))
    rng = substream(k, f"roc_{split}_{voice}")
    items = ([(t, "in") for t in UTTERANCES] + [(t, "near") for t in NEAR[split]] +
             [(t, "far") for t in FAR[split]])
    out = []
    for text, kind in items:
        rate = 150 + 20 * (k % 2)
        r = rec.recognize(add_noise(synthesize(text, voice=voice, rate_wpm=rate), SNR_DB, rng))
        out.append({"split": split, "voice": voice, "text": text, "kind": kind, "reason": r.reason,
                    "decoded": r.text, "tag": r.tag, "gap": r.gap_nats_per_frame,
                    "margin": r.near_margin_nats_per_frame, "near_text": r.near_text,
                    "want": UTTERANCES.get(text)})
    return out


def collect(workers: int = 2) -> list[dict[str, Any]]:
    """Synthesise and recognise both sets; one record per utterance."""
    jobs = [(split, v, i) for split, voices in VOICES.items() for i, v in enumerate(voices)]
    with ProcessPoolExecutor(workers) as ex:
        return [r for recs in ex.map(_voice_records, jobs) for r in recs]


def _accepted(r: dict[str, Any], margin: float | None) -> bool:
    """Accepted by the phone-loop recogniser (margin None) or with the near-miss margin ``margin``."""
    if r["reason"] != "ok":
        return False
    m = r["margin"]
    return margin is None or m is None or not math.isfinite(m) or m <= margin


def rates(recs: list[dict[str, Any]], margin: float | None) -> dict[str, float]:
    """False reject (in-grammar not accepted with its own tag), wrong tag, false accept near / far."""
    def mean(xs: list[bool]) -> float:
        return float(np.mean(xs)) if xs else float("nan")

    ins = [r for r in recs if r["kind"] == "in"]
    return {
        "false_reject": mean([not (_accepted(r, margin) and r["tag"] == r["want"]) for r in ins]),
        "wrong_tag": mean([_accepted(r, margin) and r["tag"] != r["want"] for r in ins]),
        "false_accept_near": mean([_accepted(r, margin) for r in recs if r["kind"] == "near"]),
        "false_accept_far": mean([_accepted(r, margin) for r in recs if r["kind"] == "far"]),
    }


def analyse(recs: list[dict[str, Any]]) -> dict[str, Any]:
    """ROC on the selection set, the operating point, and before/after rates on both sets."""
    sel = [r for r in recs if r["split"] == "selection"]
    ev = [r for r in recs if r["split"] == "evaluation"]
    base = rates(sel, None)
    roc = [{"margin": float(m), **rates(sel, float(m))} for m in MARGINS]
    ok = [p for p in roc if p["false_reject"] <= base["false_reject"] + MAX_FR_RISE + 1e-12]
    chosen = min(ok, key=lambda p: p["margin"])["margin"] if ok else float(MARGINS[-1])
    return {
        "snr_db": SNR_DB, "voices": VOICES, "rule": f"strictest margin with FR <= FR(before) + {MAX_FR_RISE}",
        "chosen_margin_nats_per_frame": chosen,
        "selection": {"before": base, "after": rates(sel, chosen), "n": len(sel)},
        "evaluation": {"before": rates(ev, None), "after": rates(ev, chosen), "n": len(ev)},
        "roc_selection": roc,
        "roc_evaluation": [{"margin": float(m), **rates(ev, float(m))} for m in MARGINS],
    }


def run(out: Path, workers: int = 2, records: Path | None = None) -> dict[str, Any]:
    """Collect (or reuse ``records``), analyse, write ``out`` and ``out`` with ``.records.json``."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if records is not None:
        recs = json.loads(Path(records).read_text(encoding="utf-8"))
    else:
        recs = collect(workers)
        out.with_suffix(".records.json").write_text(json.dumps(recs), encoding="utf-8")
    res = analyse(recs)
    out.write_text(json.dumps(res, indent=1), encoding="utf-8")
    return res

"""Speech benchmark: recognition latency of the continuous listener (issue 15; target < 300 ms median).

Latency = time from the end of the spoken word to the event: the VAD's hangover (stream time; the audio
after the word must have arrived before the utterance can close) plus the recogniser's computing time
(wall clock) plus at most one fed block (20 ms here). Each Table II sentence is spoken in three voices
inside room noise and streamed through ``hri.listener.Listener`` in 20 ms blocks.

Reference (same process, same utterances): one decode of the grammar search alone, the least any
grammar recogniser must do; ``latency_vs_grammar_decode`` is the ratio of the medians.

Run: ``PYTHONPATH=src python benchmarks/bench_speech.py [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

VOICES = ("en-us", "en-gb", "en-us+f3")
BLOCK = 320  # 20 ms at 16 kHz


def bench_listener() -> dict[str, float]:
    from dressbot.hri.audio import Audio, to_int16
    from dressbot.hri.grammar import UTTERANCES
    from dressbot.hri.listener import Listener
    from dressbot.hri.speech import SpeechRecognizer
    from dressbot.hri.tts import synthesize

    rec = SpeechRecognizer()
    lat, compute, ref, hits, n = [], [], [], 0, 0
    rng = np.random.default_rng(0)
    for voice in VOICES:
        for text, tag in UTTERANCES.items():
            x = synthesize(text, voice=voice).samples.astype(np.float64)
            y = np.concatenate([rng.normal(0, 30, 8000), x + rng.normal(0, 30, len(x)), rng.normal(0, 30, 8000)])
            lis = Listener(rec)
            events = []
            for i in range(0, len(y), BLOCK):
                events += lis.feed(y[i:i + BLOCK])
            events += lis.flush()
            n += 1
            for ev in events:
                lat.append(ev.detected_s - ev.end_s + ev.compute_s + BLOCK / 16000.0)
                compute.append(ev.compute_s)
            hits += any(ev.tag == tag for ev in events)
            audio = Audio(to_int16(y), 16000)
            t = time.perf_counter()
            rec.best_sentence(audio)  # reference: the grammar search alone, no rejection
            ref.append(time.perf_counter() - t)
    return {
        "listener_latency_ms_median": 1e3 * statistics.median(lat),
        "listener_latency_ms_max": 1e3 * max(lat),
        "recognizer_compute_ms_median": 1e3 * statistics.median(compute),
        "grammar_decode_ms_median": 1e3 * statistics.median(ref),
        "latency_vs_grammar_decode": statistics.median(lat) / statistics.median(ref),
        "latency_vs_300ms_target": statistics.median(lat) / 0.300,
        "utterances": n, "recognised_with_own_tag": hits,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res: dict[str, object] = {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0], **bench_listener()}
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        for k, v in res.items():
            print(f"{k:32s} {v:.3f}" if isinstance(v, float) else f"{k:32s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

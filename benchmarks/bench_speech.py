"""Speech benchmark (issue 15): recognition latency per utterance (target < 300 ms median), the listener's
end of word -> event latency, and end of a spoken "stop" -> zero commanded velocity while the arm moves
(target <= 400 ms).

1. *Recogniser* and *listener*: each grammar sentence is spoken in three voices inside room noise and
   streamed through ``hri.listener.Listener`` in 20 ms blocks. Recognition latency = the recogniser's
   computing time per utterance (wall clock); listener latency = end of the spoken word -> event: the
   VAD's hangover (stream time; the audio after the word must have arrived before the utterance can
   close) plus the recogniser's computing time plus at most one fed block (20 ms).
2. *Stop*: the whole live path in real time, as ``shoe assist --voice`` runs it on a microphone: a
   recorded "stop" in room noise is delivered in 20 ms blocks at the pace of its recording
   (``hri.audio.RealTimeBlocks``, in place of the microphone) to the listener thread of
   ``tasks.shoe.dialogue.LiveCommands``; the session (kinematic WAM, 100 Hz control, paced to the wall
   clock) runs a pick started by "yes", and "stop" starts 0.6-1.4 s into the stream. Latency = wall-clock
   time of ``Arm.halt`` (the command set to zero) minus the wall-clock time of the end of the word (last
   sample above 1 % of its peak; the stream's clock starts at its first block). The microphone's own
   buffering is not included.

Reference (same process, same utterances): one decode of the grammar search alone, the least any
grammar recogniser must do; ``*_vs_grammar_decode`` are ratios of medians. The machine's 1-minute load
average is printed before and after (2 cores shared).

Run: ``PYTHONPATH=src python benchmarks/bench_speech.py [--json] [--stop-runs N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

from dressbot.hri.audio import Audio, to_int16

VOICES = ("en-us", "en-gb", "en-us+f3")
BLOCK = 320  # 20 ms at 16 kHz


def bench_listener() -> dict[str, float]:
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
        "recognizer_compute_ms_median": 1e3 * statistics.median(compute),
        "recognizer_compute_ms_max": 1e3 * max(compute),
        "recognizer_vs_300ms_target": statistics.median(compute) / 0.300,
        "listener_latency_ms_median": 1e3 * statistics.median(lat),
        "listener_latency_ms_max": 1e3 * max(lat),
        "grammar_decode_ms_median": 1e3 * statistics.median(ref),
        "latency_vs_grammar_decode": statistics.median(lat) / statistics.median(ref),
        "utterances": n, "recognised_with_own_tag": hits,
    }


def bench_stop(runs: int) -> dict[str, float]:
    """End of a spoken "stop" -> zero commanded velocity, live path in real time (module docstring)."""
    from dressbot.hri.audio import RealTimeBlocks
    from dressbot.hri.grammar import parse_text
    from dressbot.hri.listener import Listener
    from dressbot.hri.speech import SpeechRecognizer
    from dressbot.hri.tts import synthesize
    from dressbot.tasks.shoe.backends import KinematicShoeBackend
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.dialogue import LiveCommands
    from dressbot.tasks.shoe.session import AssistantSession

    rec = SpeechRecognizer()
    cfg = AssistConfig()
    rng = np.random.default_rng(1)
    words = {v: synthesize("stop", voice=v).samples.astype(np.float64) for v in VOICES}
    e2e, heard_to_halt, ref, missed = [], [], [], 0
    for k in range(runs):
        voice = VOICES[k % len(VOICES)]
        x = words[voice]
        onset_s = 0.6 + 0.8 * k / max(1, runs - 1)
        y = rng.normal(0, 30, int((onset_s + 2.5) * 16000))
        i0 = int(onset_s * 16000)
        y[i0:i0 + len(x)] += x
        loud = np.flatnonzero(np.abs(x) > 0.01 * np.abs(x).max())
        word_end_s = onset_s + (loud[-1] + 1) / 16000.0
        backend = KinematicShoeBackend(cfg, control_period_s=0.01)
        session = AssistantSession(cfg, robot=backend.motion)
        for text in ("begin", "take the red shoe"):
            session.handle_command(parse_text(text), heard=text)
        arm = backend.robot.arm("arm")
        halts: list[float] = []
        orig_halt = arm.halt

        def halt(orig=orig_halt, halts=halts) -> None:  # type: ignore[no-untyped-def]
            orig()
            halts.append(time.perf_counter())

        arm.halt = halt  # type: ignore[method-assign]
        stream = RealTimeBlocks(y, 16000, block_s=BLOCK / 16000.0)
        session.commands = src = LiveCommands(Listener(rec), stream.read_block)
        session.handle_command(parse_text("yes"), heard="yes")  # the pick, paced to the wall clock
        src.close()
        t_word_end = (stream.t0_wall_s or 0.0) + word_end_s
        after = [t for t in halts if t > t_word_end]
        if not session.log.stop_latencies_s or not after:
            missed += 1
            continue
        e2e.append(after[0] - t_word_end)
        heard_to_halt.append(session.log.stop_latencies_s[0])
        # reference: the grammar search alone on what the listener handed over (pre-roll, word, hangover)
        utt = y[max(0, i0 - 3200):int(word_end_s * 16000) + 2400]
        t = time.perf_counter()
        rec.best_sentence(Audio(to_int16(utt), 16000))
        ref.append(time.perf_counter() - t)
    if not e2e:
        return {"stop_runs": runs, "stop_missed": missed}
    return {
        "stop_to_zero_velocity_ms_median": 1e3 * statistics.median(e2e),
        "stop_to_zero_velocity_ms_max": 1e3 * max(e2e),
        "stop_vs_400ms_target": statistics.median(e2e) / 0.400,
        "stop_vs_grammar_decode": statistics.median(e2e) / statistics.median(ref),
        "stop_heard_to_halt_ms_median": 1e3 * statistics.median(heard_to_halt),
        "stop_runs": runs, "stop_missed": missed,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--stop-runs", type=int, default=15, help="real-time stop runs (about 3 s each)")
    args = ap.parse_args()
    res: dict[str, object] = {"cpus": os.cpu_count(), "load_1min_before": os.getloadavg()[0], **bench_listener(),
                              **bench_stop(args.stop_runs), "load_1min_after": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        for k, v in res.items():
            print(f"{k:32s} {v:.3f}" if isinstance(v, float) else f"{k:32s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

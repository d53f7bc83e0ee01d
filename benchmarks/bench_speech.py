"""Speech benchmark (issue 15): recognition latency per utterance (target < 300 ms median), the listener's
end of word -> event latency, and end of a spoken "stop" -> zero commanded velocity while the arm moves
(target <= 400 ms).

1. *Recogniser* and *listener*: each grammar sentence is spoken in three voices inside room noise and
   streamed through ``hri.listener.Listener`` in 10 ms blocks. Recognition latency = the recogniser's
   computing time per utterance: CPU time of the recognising thread (``recognizer_cpu_*``, what the
   < 300 ms target is read against on a shared machine) and wall clock (``recognizer_compute_*``,
   which grows with the machine's load); listener latency = end of the spoken word -> event: the
   VAD's hangover (stream time; the audio after the word must have arrived before the utterance can
   close) plus the recogniser's computing time plus at most one fed block (10 ms).
2. *Stop*: the whole live path in real time, as ``shoe assist --voice`` runs it on a microphone: a
   recorded "stop" in room noise is delivered in 10 ms blocks at the pace of its recording
   (``hri.audio.RealTimeBlocks``, in place of the microphone) to the listener thread of
   ``tasks.shoe.dialogue.LiveCommands``; the session (kinematic WAM, 100 Hz control, paced to the wall
   clock) runs a pick started by "yes"; the stream starts with the pick's first control period, and
   "stop" starts 0.3-0.9 s into it (during the ~2 s approach to the shoe). Latency = wall-clock time of
   the ``Arm.halt`` that the heard stop caused (the command set to zero) minus the wall-clock time of
   the end of the word (last sample above 1 % of its peak; the stream's clock starts at its first
   block). The microphone's own buffering is not included.

References (same process, same utterances): one decode of the grammar search alone, the least any
grammar recogniser must do (``*_vs_grammar_decode``: ratios of medians), and the recogniser before test 4
(template matching) was added (``RecognizerConfig(templates=False)``; ``recognizer_vs_before``, and how
many of its accept/tag decisions the current one repeats). The machine's 1-minute load
average is printed before and after (2 cores shared).

Run: ``PYTHONPATH=src python benchmarks/bench_speech.py [--json] [--stop-runs N]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import threading
import time

import numpy as np

from dressbot.hri.audio import Audio, to_int16

VOICES = ("en-us", "en-gb", "en-us+f3")
BLOCK = 160  # 10 ms at 16 kHz: one VAD frame (hri.audio.MicrophoneStream's block; 20 ms before the fifth session)


class _Recorded:
    """The recogniser, keeping each utterance the listener handed over (for the references)."""

    def __init__(self, rec) -> None:  # type: ignore[no-untyped-def]
        self.rec = rec
        self.audio: list[Audio] = []
        self.cpu_s: list[float] = []
        self.wall_s: list[float] = []
        self.results: list[object] = []
        self.listener = None  # set: the stream time at which the VAD closed each utterance is kept
        self.closed_s: list[float] = []

    def recognize(self, audio: Audio):  # type: ignore[no-untyped-def]
        self.audio.append(audio)
        if self.listener is not None:
            self.closed_s.append(self.listener.time_s)
        t, w = time.thread_time(), time.perf_counter()
        r = self.rec.recognize(audio)
        self.cpu_s.append(time.thread_time() - t)
        self.wall_s.append(time.perf_counter() - w)
        self.results.append(r)
        return r


def bench_listener() -> dict[str, float]:
    from dressbot.hri.grammar import UTTERANCES
    from dressbot.hri.listener import Listener
    from dressbot.hri.speech import RecognizerConfig, SpeechRecognizer
    from dressbot.hri.tts import synthesize

    rec = SpeechRecognizer()
    full = SpeechRecognizer(RecognizerConfig(templates=False))  # before: the decoder's tests 1-3 alone
    lat, compute, ref, before, hits, n, same = [], [], [], [], 0, 0, 0
    cpu, ref_cpu, before_cpu = [], [], []
    rng = np.random.default_rng(0)
    for voice in VOICES:
        for text, tag in UTTERANCES.items():
            x = synthesize(text, voice=voice).samples.astype(np.float64)
            y = np.concatenate([rng.normal(0, 30, 8000), x + rng.normal(0, 30, len(x)), rng.normal(0, 30, 8000)])
            recorded = _Recorded(rec)
            lis = Listener(recorded)  # type: ignore[arg-type]
            events = []
            for i in range(0, len(y), BLOCK):
                events += lis.feed(y[i:i + BLOCK])
            events += lis.flush()
            n += 1
            cpu += recorded.cpu_s
            for ev, audio in zip(events, recorded.audio, strict=True):
                lat.append(ev.detected_s - ev.end_s + ev.compute_s + BLOCK / 16000.0)
                compute.append(ev.compute_s)
                t, c = time.perf_counter(), time.thread_time()
                rec.best_sentence(audio)  # reference: the grammar search alone, no rejection
                ref.append(time.perf_counter() - t)
                ref_cpu.append(time.thread_time() - c)
                t, c = time.perf_counter(), time.thread_time()
                r_full = full.recognize(audio)
                before.append(time.perf_counter() - t)
                before_cpu.append(time.thread_time() - c)
                r = ev.recognition
                same += (r.accepted, r.tag) == (r_full.accepted, r_full.tag)
            hits += any(ev.tag == tag for ev in events)
    return {
        "recognizer_cpu_ms_median": 1e3 * statistics.median(cpu),
        "recognizer_cpu_ms_max": 1e3 * max(cpu),
        "recognizer_cpu_vs_300ms_target": statistics.median(cpu) / 0.300,
        "grammar_decode_cpu_ms_median": 1e3 * statistics.median(ref_cpu),
        "recognizer_cpu_vs_grammar_decode": statistics.median(cpu) / statistics.median(ref_cpu),
        "recognizer_before_cpu_ms_median": 1e3 * statistics.median(before_cpu),
        "recognizer_cpu_vs_before": statistics.median(cpu) / statistics.median(before_cpu),
        "recognizer_compute_ms_median": 1e3 * statistics.median(compute),
        "recognizer_compute_ms_max": 1e3 * max(compute),
        "recognizer_vs_300ms_target": statistics.median(compute) / 0.300,
        "recognizer_vs_grammar_decode": statistics.median(compute) / statistics.median(ref),
        "recognizer_before_ms_median": 1e3 * statistics.median(before),
        "recognizer_vs_before": statistics.median(compute) / statistics.median(before),
        "same_decision_as_before": same,
        "listener_latency_ms_median": 1e3 * statistics.median(lat),
        "listener_latency_ms_max": 1e3 * max(lat),
        "grammar_decode_ms_median": 1e3 * statistics.median(ref),
        "latency_vs_grammar_decode": statistics.median(lat) / statistics.median(ref),
        "utterances": n, "events": len(compute), "recognised_with_own_tag": hits,
    }


def bench_stop(runs: int, vad=None, block: int = BLOCK, prefix: str = "stop") -> dict[str, float]:  # type: ignore[no-untyped-def]
    """End of a spoken "stop" -> zero commanded velocity, live path in real time (module docstring).

    ``vad`` (a ``VadConfig``; None: the default) and ``block`` [samples] select the chain (``--before``:
    the fourth session's 150 ms hangover and 20 ms blocks); result keys start with ``prefix``.
    """
    from dressbot.hri.audio import RealTimeBlocks
    from dressbot.hri.grammar import parse_text
    from dressbot.hri.listener import Listener, VadConfig
    from dressbot.hri.speech import SpeechRecognizer
    from dressbot.hri.tts import synthesize
    from dressbot.tasks.shoe.backends import KinematicShoeBackend
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.dialogue import LiveCommands
    from dressbot.tasks.shoe.session import AssistantSession

    vad = vad or VadConfig()
    rec = SpeechRecognizer()
    cfg = AssistConfig()
    rng = np.random.default_rng(1)
    words = {v: synthesize("stop", voice=v).samples.astype(np.float64) for v in VOICES}
    e2e, heard_to_halt, ref, missed, at_rest, not_heard = [], [], [], 0, 0, 0
    close_s, stop_cpu_s, stop_wall_s = [], [], []  # the chain's parts, per measured run
    for k in range(runs):
        voice = VOICES[k % len(VOICES)]
        x = words[voice]
        onset_s = 0.3 + 0.6 * k / max(1, runs - 1)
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
        halts: list[float] = []  # wall-clock times of the halts a heard stop caused
        orig_halt = arm.halt

        def halt(orig=orig_halt, halts=halts, session=session) -> None:  # type: ignore[no-untyped-def]
            orig()
            if session.interrupt_requested():  # not the gripper's own hold before it closes
                halts.append(time.perf_counter())

        arm.halt = halt  # type: ignore[method-assign]
        stream = RealTimeBlocks(y, 16000, block_s=block / 16000.0)
        moving = threading.Event()  # the stream starts with the pick's first control period
        orig_step = backend.robot.step

        def step(orig=orig_step, moving=moving) -> None:  # type: ignore[no-untyped-def]
            moving.set()
            orig()

        def read(stream=stream, moving=moving):  # type: ignore[no-untyped-def]
            moving.wait()
            return stream.read_block()

        backend.robot.step = step  # type: ignore[method-assign]
        recorded = _Recorded(rec)
        lis = Listener(recorded, config=vad)  # type: ignore[arg-type]
        recorded.listener = lis  # type: ignore[assignment]
        session.commands = src = LiveCommands(lis, read)
        session.handle_command(parse_text("yes"), heard="yes")  # the pick, paced to the wall clock
        src.close()
        t_word_end = (stream.t0_wall_s or 0.0) + word_end_s
        after = [t for t in halts if t > t_word_end]
        if not any(h.command is not None and h.command.tag == "stop" for h in src.heard):
            not_heard += 1  # rejected or misrecognised
            print(f"stop run {k} ({voice}): heard {[(h.heard, h.command) for h in src.heard]}", file=sys.stderr)
            continue
        if not session.log.stop_latencies_s:
            missed += 1  # heard only after the pick ended
            continue
        if not after:  # heard between two moves (the arm at rest, its command already zero)
            at_rest += 1
            continue
        e2e.append(after[0] - t_word_end)
        heard_to_halt.append(session.log.stop_latencies_s[0])
        i_stop = next(i for i, r in enumerate(recorded.results)
                      if r.accepted and r.tag == "stop")  # type: ignore[attr-defined]
        close_s.append(recorded.closed_s[i_stop] - word_end_s)
        stop_cpu_s.append(recorded.cpu_s[i_stop])
        stop_wall_s.append(recorded.wall_s[i_stop])
        # reference: the grammar search alone on what the listener handed over (pre-roll, word, hangover)
        utt = y[max(0, i0 - 3200):int((word_end_s + vad.hangover_s) * 16000)]
        t = time.perf_counter()
        rec.best_sentence(Audio(to_int16(utt), 16000))
        ref.append(time.perf_counter() - t)
    if not e2e:
        return {f"{prefix}_runs": runs, f"{prefix}_missed": missed, f"{prefix}_heard_at_rest": at_rest,
                f"{prefix}_not_recognised": not_heard}
    return {
        f"{prefix}_to_zero_velocity_ms_median": 1e3 * statistics.median(e2e),
        f"{prefix}_to_zero_velocity_ms_max": 1e3 * max(e2e),
        f"{prefix}_vs_400ms_target": statistics.median(e2e) / 0.400,
        f"{prefix}_vs_grammar_decode": statistics.median(e2e) / statistics.median(ref),
        f"{prefix}_heard_to_halt_ms_median": 1e3 * statistics.median(heard_to_halt),
        # the chain: end of the word -> the VAD closes the utterance (stream time: its end-of-speech
        # frame + the hangover), then the recognition (CPU of the listening thread, and wall clock)
        f"{prefix}_word_end_to_vad_close_ms_median": 1e3 * statistics.median(close_s),
        f"{prefix}_recognizer_cpu_ms_median": 1e3 * statistics.median(stop_cpu_s),
        f"{prefix}_recognizer_wall_ms_median": 1e3 * statistics.median(stop_wall_s),
        f"{prefix}_runs": runs, f"{prefix}_missed": missed, f"{prefix}_heard_at_rest": at_rest,
        f"{prefix}_not_recognised": not_heard,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--stop-runs", type=int, default=15, help="real-time stop runs (about 3 s each)")
    ap.add_argument("--stop-only", action="store_true", help="only the real-time stop runs")
    ap.add_argument("--before", action="store_true",
                    help="also the stop runs with the fourth session's chain (150 ms hangover, 20 ms blocks)")
    args = ap.parse_args()
    res: dict[str, object] = {"cpus": os.cpu_count(), "load_1min_before": os.getloadavg()[0]}
    if not args.stop_only:
        res |= bench_listener()
    res |= {**bench_stop(args.stop_runs), "load_1min_after": os.getloadavg()[0]}
    if args.before:
        from dressbot.hri.listener import VadConfig

        res |= {**bench_stop(args.stop_runs, VadConfig(hangover_s=0.150), 320, prefix="before_stop"),
                "load_1min_after_before": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        for k, v in res.items():
            print(f"{k:32s} {v:.3f}" if isinstance(v, float) else f"{k:32s} {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

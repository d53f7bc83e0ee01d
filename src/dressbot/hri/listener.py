"""Continuous listening: voice-activity detection over a stream, one recognition per utterance.

The paper's system listened all the time (Kinect 2 microphone array, Microsoft Speech Platform); the
earlier dressbot front end was a 3 s push-to-talk block, so a "stop" said during a motion was not
heard. :class:`Listener` takes audio in blocks of any size (``feed``), segments it into utterances with
an energy / zero-crossing voice-activity detector over 10 ms frames, recognises each utterance with
:class:`dressbot.hri.speech.SpeechRecognizer` as soon as it ends, and returns the results from
``poll`` with the stream time at which the speech ended. It does no I/O and keeps its own clock (the
number of samples fed), so it runs the same stepped in simulated time (tests, the study) or from a
thread reading a microphone (:func:`listen_in_thread`).

VAD (our choice; classical energy + zero-crossing-rate detector, e.g. Rabiner & Sambur 1975):

- frame energy ``E`` [dBFS] = 10 log10 of the mean square of a 10 ms frame over full scale; the noise
  floor ``N`` follows the energy of non-speech frames (instantly downwards, with a 0.5 s time constant
  upwards), starting at :attr:`VadConfig.initial_floor_dbfs`;
- a frame is *speech* when ``E > N + 9 dB`` (voiced sounds), or when ``E > N + 4 dB`` and its
  zero-crossing rate is above 0.25 crossings/sample (unvoiced fricatives such as the "s" of "stop",
  whose energy is low but whose ZCR is high); frames below -65 dBFS are never speech;
- an utterance starts after 3 consecutive speech frames (30 ms) and ends after 120 ms without speech
  (the hangover). End-pointing needs one: the closure of a stop consonant and the pause between two
  words are non-speech frames inside a sentence, and an utterance closed there is cut in two. Measured
  on the evaluation set's tuning part (8 espeak-ng speakers x 39 sentences x clean/30/15 dB, each in
  room noise of 4 seeds, 3,744 streams through this VAD; fifth session, docs/shoe.md): the longest
  non-speech run inside a sentence is 80 ms ("yes", en-us+f2 at 140 words/min; 70 ms in "abort");
  120 ms is that plus half of it as margin (was 150 ms, which every "stop" waits for). Its audio is
  sent to the recogniser with 200 ms of the stream before the onset and the hangover after the last
  speech frame, so the recogniser sees silence on both sides. An utterance longer than 6 s is cut there.

The *end time* of an event is the end of its last speech frame (the end of the word, up to one frame);
the event becomes available 120 ms later (the hangover) plus the recogniser's computing time.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.hri.audio import RECOGNIZER_RATE_HZ, Audio
from dressbot.hri.speech import Recognition, SpeechRecognizer, shared_recognizer


@dataclass(frozen=True)
class VadConfig:
    """Voice-activity detector parameters (all our choice, see the module docstring).

    Attributes:
        frame_s: analysis frame [s].
        speech_above_floor_db: energy above the noise floor that makes a frame speech [dB].
        fricative_above_floor_db: lower energy margin for frames with a high zero-crossing rate [dB].
        fricative_min_zcr: zero-crossing rate of such frames [crossings/sample].
        min_energy_dbfs: frames below this are never speech [dBFS].
        initial_floor_dbfs: noise floor before any frame was seen [dBFS].
        floor_rise_tau_s: time constant of the floor's rise during non-speech [s].
        onset_frames: consecutive speech frames that start an utterance.
        hangover_s: non-speech time that ends an utterance [s].
        preroll_s: audio before the onset handed to the recogniser [s].
        max_utterance_s: an utterance is cut at this length [s].
    """

    frame_s: float = 0.010
    speech_above_floor_db: float = 9.0
    fricative_above_floor_db: float = 4.0
    fricative_min_zcr: float = 0.25
    min_energy_dbfs: float = -65.0
    initial_floor_dbfs: float = -60.0
    floor_rise_tau_s: float = 0.5
    onset_frames: int = 3
    hangover_s: float = 0.120
    preroll_s: float = 0.200
    max_utterance_s: float = 6.0


@dataclass(frozen=True)
class ListenEvent:
    """One utterance heard and recognised.

    Attributes:
        recognition: the recogniser's result (``tag``/``accepted``/``confidence`` ...).
        start_s: stream time of the utterance's first speech frame [s].
        end_s: stream time of the end of its last speech frame [s] (the end of the spoken word).
        detected_s: stream time at which the VAD closed the utterance (``end_s`` + hangover) [s].
        compute_s: wall-clock time the recogniser took [s].
    """

    recognition: Recognition
    start_s: float
    end_s: float
    detected_s: float
    compute_s: float

    @property
    def tag(self) -> str | None:
        """The accepted command's tag, else None."""
        return self.recognition.tag if self.recognition.accepted else None


def frame_features(frame: NDArray[np.float64]) -> tuple[float, float]:
    """(energy [dBFS], zero-crossing rate [crossings/sample]) of one frame of int16-scaled samples."""
    ms = float(np.mean(frame * frame)) / (32768.0 * 32768.0)
    energy_dbfs = 10.0 * np.log10(ms + 1e-12)
    signs = np.signbit(frame)
    zcr = float(np.count_nonzero(signs[1:] != signs[:-1])) / max(1, len(frame) - 1)
    return float(energy_dbfs), zcr


class Listener:
    """Stream segmenter + recogniser (not thread-safe by itself; see :func:`listen_in_thread`).

    Args:
        recognizer: the recogniser (the process-wide default when None).
        rate_hz: sample rate of the fed audio [Hz] (16 kHz: the recogniser's rate; others are resampled
            per utterance by the recogniser).
        config: VAD parameters.
    """

    def __init__(self, recognizer: SpeechRecognizer | None = None, rate_hz: int = RECOGNIZER_RATE_HZ,
                 config: VadConfig | None = None) -> None:
        if rate_hz <= 0:
            raise InputError(f"listener: rate_hz must be positive (got {rate_hz})")
        self.recognizer = recognizer if recognizer is not None else shared_recognizer()
        self.rate_hz = int(rate_hz)
        self.config = config or VadConfig()
        c = self.config
        self._frame_n = max(1, round(c.frame_s * rate_hz))
        self._hang_frames = max(1, round(c.hangover_s / c.frame_s))
        self._preroll_frames = round(c.preroll_s / c.frame_s)
        self._max_frames = round(c.max_utterance_s / c.frame_s)
        self._alpha = 1.0 - float(np.exp(-c.frame_s / c.floor_rise_tau_s))
        self._pending = np.zeros(0, dtype=np.float64)
        self._history: deque[NDArray[np.float64]] = deque(maxlen=self._preroll_frames + c.onset_frames)
        self._utt: list[NDArray[np.float64]] = []
        self._frame_index = 0  # frames processed so far (the stream clock)
        self._floor_db = c.initial_floor_dbfs
        self._run = 0  # consecutive speech frames before an onset
        self._silent = 0  # consecutive non-speech frames inside an utterance
        self._in_utt = False
        self._start_frame = 0
        self._last_speech_frame = 0
        self._events: list[ListenEvent] = []

    @property
    def time_s(self) -> float:
        """Stream time: the duration of the audio fed and analysed so far [s]."""
        return self._frame_index * self._frame_n / self.rate_hz

    @property
    def in_utterance(self) -> bool:
        """True while the VAD is inside an utterance."""
        return self._in_utt

    def is_speech(self, energy_dbfs: float, zcr: float) -> bool:
        """The VAD's frame decision against the current noise floor."""
        c = self.config
        if energy_dbfs < c.min_energy_dbfs:
            return False
        if energy_dbfs > self._floor_db + c.speech_above_floor_db:
            return True
        return energy_dbfs > self._floor_db + c.fricative_above_floor_db and zcr > c.fricative_min_zcr

    def feed(self, samples: NDArray[np.generic]) -> list[ListenEvent]:
        """Analyse more audio (int16-scaled samples, any block size); returns the events it completed.

        The same events are also queued for :meth:`poll`.
        """
        x = np.asarray(samples, dtype=np.float64).reshape(-1)
        if x.size and not np.all(np.isfinite(x)):
            raise InputError("listener: audio block contains NaN or Inf samples")
        buf = np.concatenate([self._pending, x]) if self._pending.size else x
        n_full = len(buf) // self._frame_n
        done: list[ListenEvent] = []
        for i in range(n_full):
            ev = self._step(buf[i * self._frame_n:(i + 1) * self._frame_n])
            if ev is not None:
                done.append(ev)
        self._pending = buf[n_full * self._frame_n:].copy()
        self._events.extend(done)
        return done

    def poll(self) -> list[ListenEvent]:
        """Events completed since the last poll (oldest first), rejected utterances included."""
        out, self._events = self._events, []
        return out

    def flush(self) -> list[ListenEvent]:
        """End of stream: close an open utterance now; returns (and queues) its event, if any."""
        done: list[ListenEvent] = []
        if self._in_utt:
            done.append(self._close())
        self._events.extend(done)
        return done

    def _step(self, frame: NDArray[np.float64]) -> ListenEvent | None:
        e, z = frame_features(frame)
        speech = self.is_speech(e, z)
        k = self._frame_index
        self._frame_index += 1
        if not speech:  # the floor follows non-speech frames: instantly down, slowly up
            self._floor_db = e if e < self._floor_db else self._floor_db + self._alpha * (e - self._floor_db)
        if not self._in_utt:
            self._history.append(frame)
            self._run = self._run + 1 if speech else 0
            if self._run >= self.config.onset_frames:
                self._in_utt = True
                self._start_frame = k - self.config.onset_frames + 1
                self._last_speech_frame = k
                self._silent = 0
                self._utt = list(self._history)
                self._history.clear()
            return None
        self._utt.append(frame)
        if speech:
            self._last_speech_frame = k
            self._silent = 0
        else:
            self._silent += 1
        if self._silent >= self._hang_frames or len(self._utt) >= self._max_frames + self._preroll_frames:
            return self._close()
        return None

    def _close(self) -> ListenEvent:
        audio = np.concatenate(self._utt)
        self._utt = []
        self._in_utt = False
        self._run = 0
        dt = self._frame_n / self.rate_hz
        t0 = time.perf_counter()
        rec = self.recognizer.recognize(Audio(np.clip(np.rint(audio), -32768, 32767).astype(np.int16), self.rate_hz))
        compute_s = time.perf_counter() - t0
        return ListenEvent(rec, self._start_frame * dt, (self._last_speech_frame + 1) * dt,
                           self._frame_index * dt, compute_s)


def listen_in_thread(listener: Listener, read_block: Callable[[], NDArray[np.generic] | None],
                     on_event: Callable[[ListenEvent], None], stop: threading.Event) -> threading.Thread:
    """Run ``listener`` on blocks from ``read_block`` (None = end of stream) in a daemon thread.

    Every completed event is passed to ``on_event`` (from the listening thread) until ``stop`` is set
    or the stream ends. Returns the started thread.
    """
    def loop() -> None:
        while not stop.is_set():
            block = read_block()
            if block is None:
                events = listener.flush()
            else:
                events = listener.feed(block)
            for ev in events:
                on_event(ev)
            if block is None:
                return

    th = threading.Thread(target=loop, name="dressbot-listener", daemon=True)
    th.start()
    return th

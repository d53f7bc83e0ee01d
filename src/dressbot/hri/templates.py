"""Whole-sentence template matching of the grammar's commands (issue 15, second-stage evidence).

A small-vocabulary classifier that is independent of pocketsphinx's acoustic model: every grammar
sentence is synthesised by espeak-ng in many *template voices* (accents and variants that neither part of
the evaluation set uses as a speaker, :data:`TEMPLATE_VOICES`), turned into MFCCs with per-utterance
mean and variance normalisation, and an utterance is compared with every template by dynamic time
warping (DTW). The result per sentence is the smallest DTW distance over its templates [mean
normalised-cepstral distance per aligned frame]; :mod:`dressbot.hri.speech` combines it with the
decoder's own tests.

Features (our choice, textbook values): 25 ms Hamming frames every 10 ms, pre-emphasis 0.97, 512-point
FFT, 26 mel bands 100-7000 Hz, a white noise floor :data:`NOISE_FLOOR_DB` below the utterance's speech
power added to the mel energies (noise robustness: a noisy utterance and a clean template look alike
under a common floor), cepstra c1-c12 and their deltas (+-2 frames), normalised per utterance.
Speech is the span of frames whose log energy is above ``floor + 0.35 (peak - floor)`` (floor: 10th
percentile, peak: 99th), padded by 3 frames. DTW: steps (1,0), (1,1), (1,2) of the utterance/template
(a template frame may be skipped, never repeated more than the utterance allows), local cost the
Euclidean distance, normalised by the utterance length (= the path length: every step advances the
utterance by one frame); vectorised over all templates at once, in float32.

Templates are built on first use with espeak-ng (about 20 s) and cached under ``out/cache/speech`` by a
hash of the voice list, the sentences, the feature parameters and the espeak-ng version; nothing is
downloaded.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dressbot.core.io import save_numpy_atomic
from dressbot.hri.audio import RECOGNIZER_RATE_HZ, Audio, resample
from dressbot.hri.grammar import UTTERANCES

#: template speakers (espeak-ng voice+variant, rate [words/min], pitch 0-99). Accents are those of the
#: tuning part (en-us, en-gb, en-gb-scotland, en-029, en-gb-x-rp); variants are none of the tuning part's
#: (f1 f2 f4 m1 m4 m6 klatt, and the plain voice) nor of the held-out part's (m2 m3 m5 m7 f3 f5 Andy
#: Annie), and the held-out accents (en-us-nyc, en-gb-x-gbclan, en-gb-x-gbcwmd) are never used. Our
#: choice; rates and pitches spread over the same ranges as the evaluation set.
TEMPLATE_VOICES: tuple[tuple[str, int, int], ...] = (
    ("en-us+m8", 150, 45), ("en-us+klatt2", 165, 55), ("en-us+Alicia", 145, 60), ("en-us+adam", 170, 40),
    ("en-us+belinda", 155, 65), ("en-us+john", 160, 35),
    ("en-gb+m8", 165, 50), ("en-gb+klatt3", 150, 45), ("en-gb+aunty", 140, 60), ("en-gb+edward", 170, 40),
    ("en-gb+linda", 160, 55),
    ("en-gb-scotland+klatt4", 155, 50), ("en-gb-scotland+robert", 145, 40), ("en-gb-scotland+steph", 170, 60),
    ("en-029+m8", 160, 45), ("en-029+Alex", 150, 55), ("en-029+anika", 165, 65),
    ("en-gb-x-rp+klatt2", 145, 50), ("en-gb-x-rp+paul", 160, 40), ("en-gb-x-rp+shelby", 155, 60),
)

FRAME_LEN = 400
HOP = 160
N_FFT = 512
N_MELS = 26
N_CEPS = 12
DITHER_RMS = 30.0
#: frames averaged into one DTW frame (20 ms; our choice, for speed: the DTW cost goes with its square)
DECIMATE = 2
#: level of the white noise floor added to every utterance's mel energies below its speech power [dB]
#: (None: none). Chosen on the tuning part (fourth session, docs/shoe.md): the templates' closest
#: sentence over the in-grammar utterances, clean / 15 dB SNR: none 99.3 / 88.2 %; 15 dB 99.3 / 92.6 %;
#: 12 dB 99.3 / 92.6 %; 9 dB 99.3 / 93.4 % (chosen: the best at 15 dB SNR); 6 dB 100.0 / 92.6 %; spectral
#: subtraction of the quietest 10 % of frames before the floor did not help (12 dB: 91.9 %, 18 dB 89.7 %)
NOISE_FLOOR_DB: float | None = 9.0


def _mel_filterbank() -> NDArray[np.float64]:
    def mel(f: NDArray[np.float64] | float) -> NDArray[np.float64]:
        return np.asarray(1127.0 * np.log1p(np.asarray(f) / 700.0))

    edges_mel = np.linspace(mel(100.0), mel(7000.0), N_MELS + 2)
    edges_hz = 700.0 * np.expm1(edges_mel / 1127.0)
    bins = np.fft.rfftfreq(N_FFT, 1.0 / RECOGNIZER_RATE_HZ)
    fb = np.zeros((N_MELS, bins.size))
    for m in range(N_MELS):
        lo, mid, hi = edges_hz[m], edges_hz[m + 1], edges_hz[m + 2]
        fb[m] = np.clip(np.minimum((bins - lo) / (mid - lo), (hi - bins) / (hi - mid)), 0.0, None)
    return fb


_FB = _mel_filterbank()
_DCT = np.cos(np.pi / N_MELS * (np.arange(N_MELS)[None, :] + 0.5) * np.arange(1, N_CEPS + 1)[:, None])
_WINDOW = np.hamming(FRAME_LEN)
#: share of a white noise's power (after pre-emphasis) in each mel band, per unit of total power
_PRE_EMPHASIS_GAIN = np.abs(1.0 - 0.97 * np.exp(-1j * np.pi * np.arange(N_FFT // 2 + 1) / (N_FFT // 2))) ** 2
_FLOOR_SHAPE = _FB @ _PRE_EMPHASIS_GAIN / _PRE_EMPHASIS_GAIN.sum()


def features(audio: Audio) -> NDArray[np.float64]:
    """Normalised MFCC + delta frames of the speech span of ``audio``, shape (frames, 24)."""
    x = audio.samples.astype(np.float64)
    if audio.rate_hz != RECOGNIZER_RATE_HZ:
        x = resample(x, audio.rate_hz, RECOGNIZER_RATE_HZ)
    x = x + np.random.default_rng(0).normal(0.0, DITHER_RMS, x.shape)
    x = np.append(x[0], x[1:] - 0.97 * x[:-1])
    n = 1 + max(0, (x.size - FRAME_LEN) // HOP)
    if x.size < FRAME_LEN:
        x = np.pad(x, (0, FRAME_LEN - x.size))
    idx = np.arange(FRAME_LEN)[None, :] + HOP * np.arange(n)[:, None]
    spec = np.abs(np.fft.rfft(x[idx] * _WINDOW, N_FFT)) ** 2
    loge = np.log(spec.sum(axis=1) + 1e-10)
    floor, peak = np.percentile(loge, 10), np.percentile(loge, 99)
    on = np.flatnonzero(loge > floor + 0.35 * (peak - floor))
    a, b = (max(0, on[0] - 3), min(n, on[-1] + 4)) if on.size else (0, n)
    mel = spec[a:b] @ _FB.T
    if NOISE_FLOOR_DB is not None:
        # the same white-noise floor under every utterance, NOISE_FLOOR_DB below its own speech power
        # (mean power of the frames above the speech threshold), shaped by the pre-emphasis: noise
        # weaker than the floor (a 15 dB SNR) mostly disappears under it, in templates and queries alike
        p_speech = float(spec[on].sum(axis=1).mean()) if on.size else float(spec.sum(axis=1).mean())
        mel = mel + p_speech * 10.0 ** (-NOISE_FLOOR_DB / 10.0) * _FLOOR_SHAPE
    c = np.log(mel + 1e-10) @ _DCT.T
    pad = np.pad(c, ((2, 2), (0, 0)), mode="edge")
    d = (pad[3:-1] - pad[1:-3] + 2.0 * (pad[4:] - pad[:-4])) / 10.0
    f = np.hstack([c, d])
    if f.shape[0] >= DECIMATE:
        f = f[: f.shape[0] // DECIMATE * DECIMATE].reshape(-1, DECIMATE, f.shape[1]).mean(axis=1)
    return np.asarray((f - f.mean(axis=0)) / (f.std(axis=0) + 1e-6))


def dtw_distances(query: NDArray[np.float64], templates: NDArray[np.float64],
                  lengths: NDArray[np.int64]) -> NDArray[np.float64]:
    """DTW distance of ``query`` (frames, dim) to each template (padded array (k, frames, dim), true lengths).

    Steps: the utterance advances one frame per step and the template 0, 1 or 2 frames; the path starts
    at both first frames and ends at both last frames; cost = summed Euclidean distance / query frames.
    A template that cannot be reached (more than twice as long as the utterance) gets ``inf``.
    """
    k, m, dim = templates.shape
    n = query.shape[0]
    # float32 (distances agree with float64 to ~1e-5 relative; half the memory traffic) and
    # preallocated buffers: the recursion over utterance frames is bound by numpy's per-call overhead
    q = query.astype(np.float32)
    t = templates.astype(np.float32)
    # local costs (n, k, m) by the expansion |q|^2 + |t|^2 - 2 q.t
    cost = (q * q).sum(axis=1)[:, None, None] + (t * t).sum(axis=2)[None] - 2.0 * (
        q @ t.reshape(k * m, dim).T).reshape(n, k, m)
    np.maximum(cost, 0.0, out=cost)
    np.sqrt(cost, out=cost)
    # acc[:, j + 2] = best cost of a path ending at template frame j; two inf columns for the steps
    acc = np.full((k, m + 2), np.inf, dtype=np.float32)
    acc[:, 2] = cost[0, :, 0]
    best = np.empty((k, m), dtype=np.float32)
    for i in range(1, n):
        np.minimum(acc[:, 2:], acc[:, 1:-1], out=best)
        np.minimum(best, acc[:, :-2], out=best)
        np.add(best, cost[i], out=acc[:, 2:])
    out = acc[np.arange(k), lengths + 1].astype(np.float64) / n
    return np.asarray(out)


@dataclass(frozen=True)
class TemplateMatch:
    """Per grammar sentence, the smallest DTW distance over its templates (sorted, best first)."""

    distances: tuple[tuple[str, float], ...]

    @cached_property
    def _by_sentence(self) -> dict[str, float]:
        return dict(self.distances)

    def distance(self, sentence: str) -> float:
        """Distance of ``sentence`` (inf if it has no template)."""
        return self._by_sentence.get(sentence, math.inf)

    def margin(self, sentence: str) -> float:
        """Distance of the closest sentence with another tag minus ``sentence``'s (> 0: ``sentence`` wins)."""
        return self.best_other_tag(sentence)[1] - self.distance(sentence)

    @property
    def best(self) -> str:
        """The closest sentence."""
        return self.distances[0][0]

    def best_other_tag(self, sentence: str) -> tuple[str, float]:
        """The closest sentence with another tag than ``sentence`` and its distance."""
        tag = UTTERANCES.get(sentence)
        for s, d in self.distances:
            if UTTERANCES[s] != tag:
                return s, d
        return "", math.inf


class TemplateSet:
    """MFCC templates of every grammar sentence in :data:`TEMPLATE_VOICES` (built once, cached)."""

    def __init__(self, voices: tuple[tuple[str, int, int], ...] = TEMPLATE_VOICES,
                 cache_dir: Path | None = None) -> None:
        from dressbot.hri.rejection_roc import CACHE_DIR, _espeak_version, cached_synthesis

        cache = Path(cache_dir) if cache_dir is not None else CACHE_DIR
        sentences = sorted(UTTERANCES)
        key = hashlib.sha256(json.dumps([voices, sentences, FRAME_LEN, HOP, N_MELS, N_CEPS, DITHER_RMS, DECIMATE,
                                         NOISE_FLOOR_DB, "v2", _espeak_version()]).encode()).hexdigest()[:20]
        path = cache / f"templates-{key}.npz"
        if path.exists():
            z = np.load(path)
            feats, lengths, names = z["feats"], z["lengths"], [str(s) for s in z["names"]]
        else:
            fl = [features(cached_synthesis(s, v, r, p, cache)) for s in sentences for v, r, p in voices]
            names = [s for s in sentences for _ in voices]
            lengths = np.array([f.shape[0] for f in fl])
            feats = np.zeros((len(fl), int(lengths.max()), fl[0].shape[1]))
            for i, f in enumerate(fl):
                feats[i, :f.shape[0]] = f
            save_numpy_atomic(path, feats=feats, lengths=lengths, names=np.array(names))  # workers may build at once
        self.feats = feats
        self.lengths = lengths.astype(np.int64)
        self.names = names

    def match(self, audio: Audio) -> TemplateMatch:
        """DTW distances of ``audio`` to every sentence (best template each)."""
        q = features(audio)
        # a template longer than twice the utterance is unreachable (inf): skip it, and the padding
        reach = np.flatnonzero(self.lengths <= 2 * q.shape[0])
        best: dict[str, float] = {s: math.inf for s in self.names}
        if reach.size:
            m = int(self.lengths[reach].max())
            d = dtw_distances(q, self.feats[reach, :m], self.lengths[reach])
            for i, x in zip(reach, d, strict=True):
                best[self.names[i]] = min(best[self.names[i]], float(x))
        return TemplateMatch(tuple(sorted(best.items(), key=lambda kv: kv[1])))


_shared: TemplateSet | None = None
_lock = threading.Lock()


def shared_templates() -> TemplateSet:
    """One :class:`TemplateSet` per process."""
    global _shared
    with _lock:
        if _shared is None:
            _shared = TemplateSet()
        return _shared

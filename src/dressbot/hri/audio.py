"""Audio in and out: WAV files of any sample rate and channel count, resampled to 16 kHz mono."""

from __future__ import annotations

import io
import wave
from dataclasses import dataclass
from math import gcd
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError

#: sample rate of the recogniser's acoustic model [Hz]
RECOGNIZER_RATE_HZ = 16000
#: WAV sample rates accepted [Hz] (our choice: below 1 kHz is no speech recording, and a header rate far
#: outside audio rates is a corrupt file; resampling from it could also need unbounded memory)
MIN_WAV_RATE_HZ = 1000
MAX_WAV_RATE_HZ = 384000


@dataclass(frozen=True)
class Audio:
    """Mono 16-bit audio.

    Attributes:
        samples: (n,) int16 samples.
        rate_hz: sample rate [Hz].
    """

    samples: NDArray[np.int16]
    rate_hz: int

    @property
    def duration_s(self) -> float:
        """Length [s]."""
        return float(len(self.samples)) / float(self.rate_hz)


def _decode_wav(data: bytes, name: str) -> tuple[NDArray[np.float64], int]:
    try:
        with wave.open(io.BytesIO(data)) as w:
            n_ch, width, rate = w.getnchannels(), w.getsampwidth(), w.getframerate()
            raw = w.readframes(w.getnframes())
    except (wave.Error, EOFError) as exc:
        why = str(exc) or "file ends inside the header"
        raise InputError(f"{name}: not a PCM WAV file ({why})", hint="convert it: sox in.ext -b 16 out.wav") from None
    if n_ch < 1:
        raise InputError(f"{name}: invalid WAV header: channels = {n_ch} (must be >= 1)")
    if not MIN_WAV_RATE_HZ <= rate <= MAX_WAV_RATE_HZ:
        raise InputError(f"{name}: invalid WAV header: rate = {rate} Hz (valid {MIN_WAV_RATE_HZ}-{MAX_WAV_RATE_HZ} Hz)")
    # espeak-ng --stdout writes a streaming header whose frame count may be wrong: trust the bytes
    usable = len(raw) - len(raw) % (n_ch * width)
    raw = raw[:usable]
    if width == 1:
        x = (np.frombuffer(raw, dtype=np.uint8).astype(np.float64) - 128.0) * 256.0
    elif width == 2:
        x = np.frombuffer(raw, dtype="<i2").astype(np.float64)
    elif width == 3:
        b = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
        v = b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16)
        v = np.where(v >= 1 << 23, v - (1 << 24), v)
        x = v.astype(np.float64) / 256.0
    elif width == 4:
        x = np.frombuffer(raw, dtype="<i4").astype(np.float64) / 65536.0
    else:
        raise InputError(f"{name}: unsupported sample width {width} bytes")
    if x.size == 0:
        raise InputError(f"{name}: WAV file has no samples (data chunk of {len(raw)} bytes)")
    x = x.reshape(-1, n_ch).mean(axis=1)
    return x, rate


def resample(x: NDArray[np.float64], rate_in_hz: int, rate_out_hz: int) -> NDArray[np.float64]:
    """Polyphase resampling of a 1-D signal (anti-aliased)."""
    if rate_in_hz == rate_out_hz:
        return x
    from scipy.signal import resample_poly

    g = gcd(rate_in_hz, rate_out_hz)
    return np.asarray(resample_poly(x, rate_out_hz // g, rate_in_hz // g), dtype=np.float64)


def to_int16(x: NDArray[np.float64]) -> NDArray[np.int16]:
    """Clip to the int16 range and convert."""
    return np.clip(np.rint(x), -32768, 32767).astype(np.int16)


def load_wav(path: str | Path, rate_hz: int = RECOGNIZER_RATE_HZ) -> Audio:
    """Read a WAV file (8/16/24/32-bit PCM, any rate, any channels) as mono at ``rate_hz``.

    Raises:
        InputError: the file is missing or not a PCM WAV file.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from None
    return wav_bytes_to_audio(data, rate_hz, name=str(p))


def wav_bytes_to_audio(data: bytes, rate_hz: int = RECOGNIZER_RATE_HZ, name: str = "audio") -> Audio:
    """Decode WAV bytes to mono ``rate_hz`` audio."""
    x, rate = _decode_wav(data, name)
    return Audio(to_int16(resample(x, rate, rate_hz)), rate_hz)


def write_wav(path: str | Path, audio: Audio) -> Path:
    """Write mono 16-bit WAV."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(p), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(audio.rate_hz)
        w.writeframes(audio.samples.astype("<i2").tobytes())
    return p


def add_noise(audio: Audio, snr_db: float, rng: np.random.Generator) -> Audio:
    """White Gaussian noise at ``snr_db`` relative to the mean power of the non-silent samples."""
    x = audio.samples.astype(np.float64)
    active = x[np.abs(x) > 0.02 * (np.abs(x).max() + 1e-9)]
    p_signal = float(np.mean(active**2)) if active.size else 0.0
    sigma = np.sqrt(p_signal / (10.0 ** (snr_db / 10.0))) if p_signal > 0 else 0.0
    return Audio(to_int16(x + rng.normal(0.0, sigma, x.shape)), audio.rate_hz)


class MicrophoneStream:
    """16 kHz mono int16 blocks from the default microphone, through sox's ``rec`` writing raw PCM.

    Args:
        block_s: length of one block [s] (the listener takes any size; 10 ms, one VAD frame: a frame is
            analysed once its block has arrived, so a longer block delays every frame but its last, and
            the end of speech, by up to a block minus a frame; 20 ms before the fifth session).
        rate_hz: capture rate [Hz].
        source: sox input instead of the default device (e.g. a WAV file, or ``-t alsa hw:1``), as sox
            arguments; None: the default microphone.

    Raises:
        DressbotError: sox is not installed.
    """

    def __init__(self, block_s: float = 0.010, rate_hz: int = RECOGNIZER_RATE_HZ,
                 source: list[str] | None = None) -> None:
        import shutil
        import subprocess

        from dressbot.core.errors import DressbotError

        exe = shutil.which("rec") if source is None else None
        exe = exe or shutil.which("sox")
        if exe is None:
            raise DressbotError("microphone capture needs sox's 'rec'", hint="apt-get install sox")
        fmt = ["-t", "raw", "-e", "signed-integer", "-b", "16", "-c", "1", "-r", str(rate_hz)]
        if source is not None:
            cmd = [exe, "-q", *source, *fmt, "-"]
        elif Path(exe).name == "rec":
            cmd = [exe, "-q", *fmt, "-"]
        else:
            cmd = [exe, "-q", "-d", *fmt, "-"]
        self.rate_hz = int(rate_hz)
        self._n_bytes = 2 * max(1, round(block_s * rate_hz))
        self._proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def read_block(self) -> NDArray[np.int16] | None:
        """The next block (blocking until it was captured); None when capture ended."""
        out = self._proc.stdout
        data = out.read(self._n_bytes) if out is not None else b""
        if not data:
            return None
        data = data[:len(data) - len(data) % 2]
        return np.frombuffer(data, dtype="<i2").astype(np.int16)

    def error(self) -> str:
        """What sox reported on stderr once capture ended ("" while it runs)."""
        if self._proc.poll() is None or self._proc.stderr is None:
            return ""
        return self._proc.stderr.read().decode(errors="replace").strip()

    def close(self) -> None:
        """Stop capturing."""
        if self._proc.poll() is None:
            self._proc.terminate()
            self._proc.wait(timeout=5)


class RealTimeBlocks:
    """Blocks of a recorded stream delivered at the pace they were recorded, as a microphone would.

    ``read_block`` sleeps until the wall-clock time at which the block's last sample would have been
    captured (the first call starts the clock). Used to measure the listener's wall-clock latency with
    known word end times (``benchmarks/bench_speech.py``).

    Args:
        samples: the stream (int16-scaled).
        rate_hz: its rate [Hz].
        block_s: block length [s].
    """

    def __init__(self, samples: NDArray[np.generic], rate_hz: int = RECOGNIZER_RATE_HZ, block_s: float = 0.010) -> None:
        import time

        self._x = np.asarray(samples, dtype=np.float64).reshape(-1)
        self.rate_hz = int(rate_hz)
        self._n = max(1, round(block_s * rate_hz))
        self._i = 0
        self._clock = time.perf_counter
        self._sleep = time.sleep
        #: wall-clock time (``time.perf_counter``) of the stream's first sample; None before the first read
        self.t0_wall_s: float | None = None

    def read_block(self) -> NDArray[np.float64] | None:
        """The next block once it is due; None at the end of the stream."""
        if self._i >= len(self._x):
            return None
        if self.t0_wall_s is None:
            self.t0_wall_s = self._clock()
        j = min(len(self._x), self._i + self._n)
        wait = self.t0_wall_s + j / self.rate_hz - self._clock()
        if wait > 0:
            self._sleep(wait)
        block, self._i = self._x[self._i:j], j
        return block

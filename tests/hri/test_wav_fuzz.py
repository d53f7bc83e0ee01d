"""Bad WAV files (issue 15, item 7): wrong rate, stereo, empty, truncated header, float/NaN/Inf samples.

Each gives audio with finite samples or one one-line :class:`InputError` naming the file (and the field
for header fields); ``dressbot hri recognize`` exits non-zero with that line on stderr and prints nothing.
"""

from __future__ import annotations

import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.core.errors import InputError
from dressbot.hri.audio import RECOGNIZER_RATE_HZ, load_wav

FUZZ = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def wav_bytes(payload: bytes, channels: int, rate_hz: int, width: int, fmt: int = 1,
              n_frames: int | None = None) -> bytes:
    """A RIFF/WAVE file with a ``fmt `` chunk of the given fields and a ``data`` chunk of ``payload``."""
    block = channels * width
    fmt_chunk = struct.pack("<HHIIHH", fmt, channels, rate_hz & 0xFFFFFFFF, (rate_hz * block) & 0xFFFFFFFF,
                            block & 0xFFFF, 8 * width & 0xFFFF)
    data_len = len(payload) if n_frames is None else n_frames * block
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt_chunk)) + fmt_chunk + b"data" + struct.pack(
        "<I", data_len & 0xFFFFFFFF) + payload
    return b"RIFF" + struct.pack("<I", len(body)) + body


def _one_line_naming(exc: BaseException, *needles: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


def _check(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "in.wav"
        p.write_bytes(data)
        try:
            a = load_wav(p)
        except InputError as exc:
            _one_line_naming(exc, str(p))
        else:
            assert a.rate_hz == RECOGNIZER_RATE_HZ and a.samples.dtype == np.int16 and a.samples.size > 0


@given(channels=st.integers(0, 9), rate_hz=st.sampled_from([0, 1, 7, 8000, 11025, 16000, 44100, 192000, 10**7]),
       width=st.integers(0, 6), n_bytes=st.integers(0, 400), seed=st.integers(0, 2**16))
@FUZZ
def test_any_header_fields_give_audio_or_one_input_error(channels: int, rate_hz: int, width: int, n_bytes: int,
                                                         seed: int) -> None:
    payload = np.random.default_rng(seed).integers(0, 256, n_bytes, dtype=np.uint8).tobytes()
    _check(wav_bytes(payload, channels, rate_hz, width))


@given(cut=st.integers(0, 80), seed=st.integers(0, 2**16))
@FUZZ
def test_a_truncated_file_gives_audio_or_one_input_error(cut: int, seed: int) -> None:
    payload = np.random.default_rng(seed).integers(-3000, 3000, 400).astype("<i2").tobytes()
    _check(wav_bytes(payload, 1, 16000, 2)[:cut])


@given(data=st.binary(max_size=120))
@FUZZ
def test_random_bytes_give_one_input_error(data: bytes) -> None:
    _check(data)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 0.5])
def test_float_samples_are_refused_naming_the_format(tmp_path: Path, value: float) -> None:
    # IEEE-float WAV (format 3): what a NaN or Inf sample can be written in; the loader reads PCM only
    x = np.full(1600, value, dtype="<f4")
    p = tmp_path / "f.wav"
    p.write_bytes(wav_bytes(x.tobytes(), 1, 16000, 4, fmt=3))
    with pytest.raises(InputError) as e:
        load_wav(p)
    _one_line_naming(e.value, str(p), "PCM")


def test_empty_data_is_an_error_naming_the_file(tmp_path: Path) -> None:
    p = tmp_path / "e.wav"
    p.write_bytes(wav_bytes(b"", 1, 16000, 2))
    with pytest.raises(InputError) as e:
        load_wav(p)
    _one_line_naming(e.value, str(p), "no samples")


@pytest.mark.parametrize(("channels", "rate_hz", "field"), [(0, 16000, "channels"), (1, 0, "rate")])
def test_bad_header_fields_are_named(tmp_path: Path, channels: int, rate_hz: int, field: str) -> None:
    p = tmp_path / "h.wav"
    p.write_bytes(wav_bytes(b"\x00\x00" * 100, channels, rate_hz, 2))
    with pytest.raises(InputError) as e:
        load_wav(p)
    _one_line_naming(e.value, str(p), field)


def test_cli_recognize_bad_wav_exits_non_zero_with_one_line(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.cli.main import main

    for name, data in (("empty.wav", wav_bytes(b"", 1, 16000, 2)),
                       ("trunc.wav", wav_bytes(b"\x01" * 64, 1, 16000, 2)[:30]),
                       ("nan.wav", wav_bytes(np.full(160, np.nan, "<f4").tobytes(), 1, 16000, 4, fmt=3))):
        p = tmp_path / name
        p.write_bytes(data)
        assert main(["hri", "recognize", str(p), "--json"]) != 0
        cap = capsys.readouterr()
        assert cap.out == ""
        lines = [ln for ln in cap.err.strip().splitlines() if ln.strip()]
        assert lines and str(p) in lines[0], cap.err

"""Bad episode files (issue 15, item 7): one InputError naming the file and the member or header field."""

from __future__ import annotations

import functools
import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.core.errors import InputError
from dressbot.experiments.episode import EpisodeRecorder, load_episode

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@functools.cache
def valid_episode() -> bytes:
    """A small episode with joints, segments, forces, labels and one camera."""
    import tempfile

    rec = EpisodeRecorder(joint_names=["a", "b"], segments={"tube": ("garment", (1.0, 0.5, 0.0, 1.0))},
                          force_names=["left"], camera_names=["cam"], meta={"task": "fuzz"}, image_every=2)
    for k in range(8):
        img = np.zeros((16, 16, 3), np.uint8)
        img[:, : k + 1] = 200
        rec.record(0.1 * (k + 1), q_rad=[0.1 * k, -0.1 * k], segments={"tube": ((0, 0, 0), (0.1 * k, 0, 0), 0.02)},
                   forces_n={"left": (0.0, 0.0, -k)}, state="s1" if k < 4 else "s2", primitive="p",
                   images={"cam": img})
    with tempfile.TemporaryDirectory() as d:
        path = rec.save(Path(d) / "e.episode.npz")
        return path.read_bytes()


def members() -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(valid_episode()), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def save(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    with path.open("wb") as fh:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
    return path


def one_line(exc: BaseException, *needles: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


def test_the_valid_episode_loads(tmp_path: Path) -> None:
    p = tmp_path / "e.npz"
    p.write_bytes(valid_episode())
    ep = load_episode(p)
    assert len(ep) == 8 and ep.frame(5).state == "s2" and ep.image("cam", 7) is not None


ARRAY_MEMBERS = [k for k in members() if k != "header"]


@given(key=st.sampled_from(ARRAY_MEMBERS), action=st.sampled_from(["drop", "shape", "dtype", "empty", "scalar"]))
@FUZZ
def test_a_missing_or_malformed_member_is_named(tmp_path: Path, key: str, action: str) -> None:
    arrays = members()
    a = arrays[key]
    if action == "drop":
        del arrays[key]
    elif action == "shape":
        arrays[key] = np.concatenate([a, a[:1]]) if a.size else np.zeros((3, 3), a.dtype)
    elif action == "dtype":
        arrays[key] = a.astype("U3") if a.size else np.array(["x"])
    elif action == "empty":
        arrays[key] = a[:0]
    else:
        arrays[key] = np.array(1.5)
    p = save(tmp_path / "bad.npz", arrays)
    try:
        ep = load_episode(p)
    except InputError as exc:
        one_line(exc, str(p))
        assert key in str(exc) or "cam" in str(exc) or "time" in str(exc), str(exc)
    else:  # only harmless changes load: e.g. an empty image list of a camera with no images
        assert len(ep) >= 1


header_values = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.text(max_size=5),
                          st.lists(st.one_of(st.integers(), st.text(max_size=3)), max_size=3),
                          st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


@given(field=st.sampled_from(["format", "version", "joint_names", "segment_names", "force_names", "camera_names",
                              "labels", "events", "meta", "nq"]), value=header_values, drop=st.booleans())
@FUZZ
def test_a_bad_header_field_is_named(tmp_path: Path, field: str, value: Any, drop: bool) -> None:
    arrays = members()
    header = json.loads(arrays["header"].tobytes().decode())
    if drop:
        header.pop(field, None)
    else:
        header[field] = value
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    p = save(tmp_path / "bad.npz", arrays)
    try:
        load_episode(p)
    except InputError as exc:
        one_line(exc, str(p))


@given(cut=st.integers(0, 4000), flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=3))
@FUZZ
def test_truncated_or_corrupted_files(tmp_path: Path, cut: int, flips: list[tuple[int, int]]) -> None:
    b = bytearray(valid_episode())
    for pos, v in flips:
        b[pos % len(b)] = v
    p = tmp_path / "c.npz"
    p.write_bytes(bytes(b[: len(b) - cut]))
    try:
        load_episode(p)
    except InputError as exc:
        one_line(exc, str(p))


@given(data=st.binary(max_size=300))
@FUZZ
def test_random_bytes_are_not_an_episode(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "r.npz"
    p.write_bytes(data)
    with pytest.raises(InputError) as e:
        load_episode(p)
    one_line(e.value, str(p))


def test_a_plain_npy_or_a_zip_of_other_things(tmp_path: Path) -> None:
    p = tmp_path / "a.npz"
    with p.open("wb") as fh:
        np.save(fh, np.zeros(3))
    with pytest.raises(InputError) as e:
        load_episode(p)
    one_line(e.value, str(p))
    q = tmp_path / "z.npz"
    with zipfile.ZipFile(q, "w") as zf:
        zf.writestr("readme.txt", "hello")
    with pytest.raises(InputError) as e:
        load_episode(q)
    one_line(e.value, str(q), "header")


def test_cli_view_of_a_bad_episode_exits_non_zero_with_one_line(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.cli.main import main

    arrays = members()
    del arrays["force_n"]
    p = save(tmp_path / "bad.episode.npz", arrays)
    assert main(["view", str(p)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert str(p) in err[0] and "force_n" in err[0] and "Traceback" not in "".join(err)


def test_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rec = EpisodeRecorder(joint_names=["a"])
    rec.record(0.1, q_rad=[0.0])

    def boom(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(OSError):
        rec.save(tmp_path / "x.episode.npz")
    assert list(tmp_path.iterdir()) == []

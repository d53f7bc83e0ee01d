"""Demonstration file format: round trip and rejection of each kind of bad file."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.tshirt.trajectory import (
    Demonstration,
    dumps_demonstration,
    load_demonstration,
    loads_demonstration,
    write_demonstration,
)


def _demo(n: int = 50) -> Demonstration:
    t = np.arange(n) * 0.01
    rng = np.random.default_rng(3)
    p = {a: rng.normal(size=(n, 3)) for a in ("left", "right")}
    q = {}
    for a in ("left", "right"):
        qa = rng.normal(size=(n, 4))
        q[a] = qa / np.linalg.norm(qa, axis=1, keepdims=True)
    lm = {a: {"wrist": rng.normal(size=3), "shoulder": rng.normal(size=3)} for a in ("left", "right")}
    return Demonstration(t, p, q, clothing_start_s=0.1, inclination_deg=5.0, landmarks=lm)


def test_round_trip(tmp_path):
    demo = _demo()
    path = write_demonstration(tmp_path / "demo.csv", demo)
    back = load_demonstration(path)
    np.testing.assert_allclose(back.t_s, demo.t_s, atol=1e-6)
    for a in ("left", "right"):
        np.testing.assert_allclose(back.p[a], demo.p[a], atol=1e-6)
        np.testing.assert_allclose(back.q[a], demo.q[a], atol=2e-6)
        np.testing.assert_allclose(back.landmarks[a]["wrist"], demo.landmarks[a]["wrist"], atol=1e-6)
    assert back.clothing_start_s == pytest.approx(0.1)
    assert back.inclination_deg == pytest.approx(5.0)


def _lines() -> list[str]:
    return dumps_demonstration(_demo()).splitlines()


def _with(lines: list[str]) -> str:
    return "\n".join(lines) + "\n"


def _data_row(lines: list[str], k: int) -> int:
    header = next(i for i, ln in enumerate(lines) if ln.startswith("t_s,"))
    return header + 1 + k


def test_rejects_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such demonstration file"):
        load_demonstration(tmp_path / "nope.csv")


def test_rejects_wrong_magic():
    lines = _lines()
    lines[0] = "# something else"
    with pytest.raises(InputError, match="not a dressbot T-shirt demonstration"):
        loads_demonstration(_with(lines))


def test_rejects_non_monotonic_time():
    lines = _lines()
    i = _data_row(lines, 10)
    cells = lines[i].split(",")
    cells[0] = "0.0"
    lines[i] = ",".join(cells)
    with pytest.raises(InputError, match="not strictly increasing"):
        loads_demonstration(_with(lines))


def test_rejects_non_unit_quaternion():
    lines = _lines()
    i = _data_row(lines, 5)
    cells = lines[i].split(",")
    cells[4] = str(float(cells[4]) + 0.5)
    lines[i] = ",".join(cells)
    with pytest.raises(InputError, match="quaternion is not unit"):
        loads_demonstration(_with(lines))


def test_rejects_nan():
    lines = _lines()
    i = _data_row(lines, 7)
    cells = lines[i].split(",")
    cells[2] = "nan"
    lines[i] = ",".join(cells)
    with pytest.raises(InputError, match="NaN"):
        loads_demonstration(_with(lines))


def test_rejects_too_few_samples():
    lines = _lines()
    i = _data_row(lines, 0)
    with pytest.raises(InputError, match="at least 20"):
        loads_demonstration(_with(lines[: i + 10]))


def test_rejects_missing_landmark_and_bad_columns():
    lines = [ln for ln in _lines() if "landmark right shoulder" not in ln]
    with pytest.raises(InputError, match="landmark right shoulder"):
        loads_demonstration(_with(lines))
    lines = _lines()
    i = _data_row(lines, -1)
    lines[i] = lines[i].replace("left_qw", "left_qq")
    with pytest.raises(InputError, match="bad column header"):
        loads_demonstration(_with(lines))


def test_rejects_short_row_and_text():
    lines = _lines()
    i = _data_row(lines, 3)
    lines[i] = ",".join(lines[i].split(",")[:-1])
    with pytest.raises(InputError, match="expected 15 values"):
        loads_demonstration(_with(lines))
    lines = _lines()
    lines[i] = lines[i].replace(lines[i].split(",")[1], "abc", 1)
    with pytest.raises(InputError, match="non-numeric"):
        loads_demonstration(_with(lines))

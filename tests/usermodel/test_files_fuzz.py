"""Bad user-model CSV and profile database files (issue 15, item 7)."""

from __future__ import annotations

import sqlite3
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.core.errors import InputError
from dressbot.usermodel.cli import read_samples_csv
from dressbot.usermodel.store import ProfileError, ProfileStore

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def one_line(exc: BaseException, *needles: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


@given(text=st.text(alphabet=st.sampled_from(list("0123456789.,-+eE \"nafix\n\r\x00é")), max_size=120))
@FUZZ
def test_csv_like_text_gives_samples_or_one_input_error(tmp_path: Path, text: str) -> None:
    p = tmp_path / "s.csv"
    p.write_text(text, encoding="utf-8")
    try:
        X = read_samples_csv(p)
    except InputError as exc:
        one_line(exc, str(p))
    else:
        assert X.ndim == 2 and X.shape[0] >= 1 and np.all(np.isfinite(X))


@given(data=st.binary(max_size=200))
@FUZZ
def test_random_bytes_give_one_input_error_or_samples(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "b.csv"
    p.write_bytes(data)
    try:
        read_samples_csv(p)
    except InputError as exc:
        one_line(exc, str(p))


@given(row=st.integers(0, 9), col=st.integers(0, 2), bad=st.sampled_from(["x", "nan", "inf", "", "1e999", "--1"]))
@FUZZ
def test_a_bad_cell_names_line_and_column(tmp_path: Path, row: int, col: int, bad: str) -> None:
    rows = [["x", "y", "z"]] + [[f"{0.1 * i + j:.3f}" for j in range(3)] for i in range(10)]
    rows[row + 1][col] = bad
    p = tmp_path / "c.csv"
    p.write_text("\n".join(",".join(r) for r in rows) + "\n", encoding="utf-8")
    with pytest.raises(InputError) as e:
        read_samples_csv(p)
    one_line(e.value, str(p), f"line {row + 2}", f"column {col + 1}")


def test_csv_with_a_huge_field_or_nul_byte(tmp_path: Path) -> None:
    for i, text in enumerate(['1,2\n"' + "3" * 200_000 + "\n", "1,2\n3,\x004\n"]):
        p = tmp_path / f"h{i}.csv"
        p.write_text(text, encoding="utf-8")
        with pytest.raises(InputError) as e:
            read_samples_csv(p)
        one_line(e.value, str(p))


def test_cli_fit_of_a_bad_csv_is_one_line_and_non_zero(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.cli.main import main

    p = tmp_path / "bad.csv"
    p.write_text("x,y\n1,2\n3,oops\n", encoding="utf-8")
    assert main(["usermodel", "fit", str(p), "--json"]) == 1
    cap = capsys.readouterr()
    assert cap.out == "" and str(p) in cap.err and "line 3, column 2" in cap.err and "Traceback" not in cap.err


# ---------------------------------------------------------------- profile database files
def _valid_db(path: Path) -> bytes:
    store = ProfileStore(path)
    store.write("ana", "shoe", {"A": 1.1, "B_rad": 0.05}, schema_version=1)
    store.merge("bob", "jacket", {"k": [1, 2, 3]}, schema_version=2)
    with sqlite3.connect(path) as con:  # fold the WAL into the main file
        con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    return path.read_bytes()


def _use(path: Path) -> None:
    """Every read and write path of the store on ``path``: fine, or one ProfileError naming the file."""
    store = ProfileStore(path)
    for op in (lambda: store.read("ana", "shoe"), lambda: store.users(),
               lambda: store.load_or_default("ana", "shoe", {"A": 1.0}, schema_version=1),
               lambda: store.merge("ana", "shoe", {"A": 1.3}, schema_version=1)):
        try:
            op()
        except ProfileError as exc:
            one_line(exc, str(path))


@given(data=st.binary(max_size=300))
@FUZZ
def test_random_bytes_as_a_profile_database(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "p.sqlite3"
    p.write_bytes(data)
    _use(p)


@given(cut=st.integers(0, 12288), flips=st.lists(st.tuples(st.integers(0, 12287), st.integers(0, 255)),
                                                  max_size=4))
@FUZZ
def test_truncated_or_corrupted_database_files(tmp_path: Path, cut: int, flips: list[tuple[int, int]]) -> None:
    good = bytearray(_valid_db(tmp_path / "good.sqlite3"))
    for pos, value in flips:
        if pos < len(good):
            good[pos] = value
    p = tmp_path / "p.sqlite3"
    p.write_bytes(bytes(good[:cut]))
    _use(p)


cell = st.one_of(st.integers(-5, 5), st.floats(allow_nan=False),  # SQLite stores NaN as NULL
                 st.text(max_size=10),
                 st.binary(max_size=10), st.sampled_from(['{"A": 1.0}', "[1]", "{", '"x"', "null", '{"A": NaN}']))


@given(version=cell, payload=cell, revision=cell, updated=cell, field_time=cell)
@FUZZ
def test_rows_with_values_of_any_type(tmp_path: Path, version: Any, payload: Any, revision: Any, updated: Any,
                                      field_time: Any) -> None:
    p = Path(tempfile.mkdtemp(dir=tmp_path)) / "p.sqlite3"  # one fresh file per example
    ProfileStore(p).write("zed", "shoe", {"A": 1.0}, schema_version=1)
    with sqlite3.connect(p) as con:
        con.execute("INSERT INTO profiles VALUES ('ana', 'shoe', ?, ?, ?, ?)", (version, payload, revision, updated))
        con.execute("INSERT INTO profile_fields VALUES ('ana', 'shoe', 'A', ?)", (field_time,))
    _use(p)
    assert ProfileStore(p).read("zed", "shoe").payload == {"A": 1.0}  # other profiles are unaffected


def test_database_of_another_program_is_a_clear_error(tmp_path: Path) -> None:
    p = tmp_path / "other.sqlite3"
    with sqlite3.connect(p) as con:
        con.execute("CREATE TABLE profiles (name TEXT)")  # same table name, other columns
        con.execute("PRAGMA user_version = 2")
    with pytest.raises(ProfileError) as e:
        ProfileStore(p).read("ana", "shoe")
    one_line(e.value, str(p))

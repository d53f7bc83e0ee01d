"""Bad input at the shoe CLI (issue 15, item 7): scripts, ``wait`` values, TLX answers and score files."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.cli.main import main


def _one_error_line(err: str, *needles: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert lines and lines[0].startswith("dressbot shoe: error:"), err
    assert all(ln.startswith(("dressbot shoe: error:", "hint:")) for ln in lines), err
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.mark.parametrize("value", ["inf", "nan", "-1", "1e9", "soon"])
def test_bad_wait_in_a_script_names_file_and_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                  value: str) -> None:
    script = tmp_path / "s.txt"
    script.write_text(f"begin\nwait {value}\n", encoding="utf-8")
    assert main(["shoe", "assist", "--script", str(script), "--json"]) == 1
    cap = capsys.readouterr()
    assert cap.out == ""
    _one_error_line(cap.err, f"{script}:2:", "wait")


def test_script_that_is_not_text(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = tmp_path / "s.txt"
    script.write_bytes(b"begin\n\xff\xfe\x00\x01")
    assert main(["shoe", "assist", "--script", str(script), "--json"]) == 1
    _one_error_line(capsys.readouterr().err, str(script), "UTF-8")


@given(answers=st.lists(st.one_of(st.floats(allow_nan=True), st.integers(-200, 300).map(str), st.text(max_size=4)),
                        max_size=8))
@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_tlx_answers_are_scored_or_one_error_and_no_file(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                         answers: list[object]) -> None:
    out = tmp_path / "scores.csv"
    out.unlink(missing_ok=True)
    text = ",".join(str(a) for a in answers)
    code = main(["shoe", "tlx", f"--answers={text}", "--save", str(out), "--json"]) if text else 0
    cap = capsys.readouterr()
    if code == 0:
        assert not text or out.read_text(encoding="utf-8").count("\n") == 2
    else:
        assert code == 1 and not out.exists()
        _one_error_line(cap.err)
        assert "tlx" in cap.err or "--answers" in cap.err


def test_tlx_save_appends_and_refuses_a_foreign_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "scores.csv"
    for _ in range(2):
        assert main(["shoe", "tlx", "--answers", "10,20,30,40,50,60", "--save", str(out), "--participant", "P1"]) == 0
    assert out.read_text(encoding="utf-8").count("P1,") == 2
    foreign = tmp_path / "other.csv"
    foreign.write_text("a,b\n1,2\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["shoe", "tlx", "--answers", "10,20,30,40,50,60", "--save", str(foreign)]) == 1
    _one_error_line(capsys.readouterr().err, str(foreign), "not a TLX score file")
    assert foreign.read_text(encoding="utf-8") == "a,b\n1,2\n"

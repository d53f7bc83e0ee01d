"""``dressbot reproduce`` machinery on stand-in sections: HTML tables parse back to summary.json numbers."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dressbot.cli.main import main
from dressbot.experiments import reproduce as rep
from dressbot.experiments import runner
from dressbot.experiments.report import read_tables

OK, FAILS, MISSING = "_fake_section_ok", "_fake_section_fails", "dressbot.tasks.no_such_system.report"


@pytest.fixture()
def stand_ins(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rep, "SECTION_MODULES",
                        {"glove": OK, "tshirt": MISSING, "shoe": FAILS, "jacket": "no_such_top_level_mod"})


def test_report_tables_parse_back_to_the_json_summary(tmp_path: Path, stand_ins: None, capsys) -> None:
    code = main(["reproduce", "--profile", "tiny", "--out", str(tmp_path), "--no-progress"])
    assert code == 1  # the present "shoe" stand-in failed
    html_text = (tmp_path / "index.html").read_text()
    summary = json.loads((tmp_path / "summary.json").read_text())
    tables, status = read_tables(html_text)

    assert status == {"glove": "ok", "tshirt": "missing", "shoe": "failed", "jacket": "missing"}
    assert {k: v["status"] for k, v in summary["sections"].items()} == status
    glove = summary["sections"]["glove"]
    parsed = tables["glove"]
    assert len(parsed) == len(glove["rows"]) == 4
    for got, want in zip(parsed, glove["rows"], strict=True):
        assert got["quantity"] == want["quantity"]
        assert got["paper"] == want["paper"]  # escaped markup comes back as text
        assert got["ours"] == want["ours"]
        assert got["ours_value"] == want["ours_value"]  # exact, not approximately
        assert not got["unchecked"]
    # and the rows' numbers are the ones in the system's own summary
    methods = glove["summary"]["methods"]
    assert parsed[0]["ours_value"] == methods["ours"]["success_rate"]
    assert parsed[1]["ours_value"] == methods["baseline"]["success_rate"]
    assert parsed[0]["ours"] == f"{methods['ours']['successes']}/12"
    assert parsed[3]["ours_value"] is None

    assert "not available:" in html_text and "simulated failure of a present section" in html_text
    assert "no module dressbot.tasks.no_such_system.report" in summary["sections"]["tshirt"]["reason"]
    assert "RuntimeError" in (tmp_path / "shoe" / "error.txt").read_text()
    assert html_text.count("data:image/png;base64,") == 1
    assert summary["meta"]["profile"] == "tiny"
    printed = capsys.readouterr().out
    assert "Table X, ours: success rate" in printed and "NOT AVAILABLE (failed)" in printed


def test_only_present_sections_that_succeed_exit_zero_and_resume(tmp_path: Path, stand_ins: None) -> None:
    outcomes, paths = rep.reproduce("tiny", tmp_path, only=["glove", "tshirt"], progress=False)
    assert [o.status for o in outcomes] == ["ok", "missing"]
    assert rep.exit_code(outcomes) == 0
    stream = tmp_path / "glove" / "trials.jsonl"
    n = len(stream.read_text().splitlines())
    first = json.loads(paths["json"].read_text())["sections"]["glove"]["rows"]
    _, paths = rep.reproduce("tiny", tmp_path, only=["glove"], progress=False)
    assert len(stream.read_text().splitlines()) == n  # second run reused the streamed trials
    assert json.loads(paths["json"].read_text())["sections"]["glove"]["rows"] == first


def test_unmarked_row_value_is_flagged(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import _fake_section_ok as fake

    from dressbot.experiments.report_types import ComparisonRow

    orig = fake.build_section

    def build(profile, out_dir, progress):  # type: ignore[no-untyped-def]
        s = orig(profile, out_dir, progress)
        s.rows.append(ComparisonRow("made up", "1", "0.123", ours_value=0.123456789))
        return s

    monkeypatch.setattr(fake, "build_section", build)
    rep.reproduce("tiny", tmp_path, only=["glove"], progress=False, modules={"glove": OK})
    tables, _ = read_tables((tmp_path / "index.html").read_text())
    assert [r["unchecked"] for r in tables["glove"]] == [False, False, False, False, True]


def test_bad_arguments_are_input_errors(tmp_path: Path, capsys) -> None:
    assert main(["reproduce", "--only", "glove,socks", "--out", str(tmp_path)]) == 1
    assert "socks" in capsys.readouterr().err


def test_use_backend_sets_the_default_of_run_trials(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DRESSBOT_BACKEND", raising=False)
    assert runner.default_backend() == ("local", None)
    with runner.use_backend("ray", "ray://head:10001"):
        assert runner.default_backend() == ("ray", "ray://head:10001")
    monkeypatch.setenv("DRESSBOT_BACKEND", "ray")
    assert runner.default_backend() == ("ray", None)
    monkeypatch.setenv("DRESSBOT_BACKEND", "spark")
    with pytest.raises(runner.InputError):
        runner.default_backend()


def test_ctrl_c_writes_a_partial_report_and_re_raises(tmp_path: Path) -> None:
    mods = {"glove": OK, "tshirt": "_fake_section_interrupt", "shoe": OK, "jacket": OK}
    with pytest.raises(KeyboardInterrupt):
        rep.reproduce("tiny", tmp_path, progress=False, modules=mods)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [v["status"] for v in summary["sections"].values()] == ["ok", "failed", "failed", "failed"]
    assert "interrupted" in summary["sections"]["shoe"]["reason"]
    _, status = read_tables((tmp_path / "index.html").read_text())
    assert status["glove"] == "ok" and status["tshirt"] == "failed"


def test_json_flag_prints_the_summary_on_stdout_only(tmp_path: Path, stand_ins: None, capsys) -> None:
    code = main(["reproduce", "--profile", "tiny", "--only", "glove", "--out", str(tmp_path), "--no-progress",
                 "--json"])
    out = capsys.readouterr()
    assert code == 0
    assert json.loads(out.out) == json.loads((tmp_path / "summary.json").read_text())
    assert "Table X, ours: success rate" in out.err


def test_sections_in_parallel_give_the_serial_report(tmp_path: Path) -> None:
    mods = {"glove": OK, "tshirt": OK, "shoe": FAILS, "jacket": MISSING}
    serial, _ = rep.reproduce("tiny", tmp_path / "serial", progress=False, modules=mods, jobs=1)
    parallel, paths = rep.reproduce("tiny", tmp_path / "parallel", progress=False, modules=mods, jobs=None)
    assert [o.key for o in parallel] == list(rep.SYSTEMS)  # report order, whichever finished first
    assert [o.status for o in parallel] == [o.status for o in serial] == ["ok", "ok", "failed", "missing"]
    assert [o.section.summary if o.section else o.reason for o in parallel] == [
        o.section.summary if o.section else o.reason for o in serial]
    assert "RuntimeError" in (tmp_path / "parallel" / "shoe" / "error.txt").read_text()
    assert json.loads(paths["json"].read_text())["sections"]["tshirt"]["status"] == "ok"

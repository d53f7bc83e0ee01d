"""The tiny profile end to end: CLI JSON shape, outputs, report section."""

import json

import pytest

from dressbot.cli.main import main


@pytest.mark.slow
def test_bench_tiny_json_outputs_and_report(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("DRESSBOT_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "jacket"
    assert main(["jacket", "bench", "--profile", "tiny", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"table2", "jacket"}
    assert {(r["images"], r["depth"]) for r in data["table2"]} == {(4, 6), (4, 10), (12, 6), (12, 10)}
    assert all(0.0 <= r["accuracy"] <= 1.0 for r in data["table2"])
    assert data["jacket"]["trials"] == 2 and set(data["jacket"]["by_mode"]) == {"personalised", "naive"}
    assert data["jacket"]["over_studies"]["studies"] == 1
    assert set(data["jacket"]["over_studies"]["by_mode"]) == {"personalised", "naive"}
    assert set(data["jacket"]["users"]) == {"0.5"}
    for name in ("table2.csv", "fig4_movement_spaces.png", "comparison.md", "summary.json", "profiles.sqlite3",
                 "users_tiny.jsonl"):
        assert (out / name).exists()
    # a single trial from the bench's forest and profiles
    assert main(["jacket", "run", "--mode", "naive", "--limitation", "0.5", "--out", str(out), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert isinstance(rec["success"], bool) and "mode" in rec["metrics"]
    # the same trial on the kinematic ablation: same start frame and draws, same code path
    assert main(["jacket", "run", "--mode", "naive", "--limitation", "0.5", "--out", str(out), "--robot", "kinematic",
                 "--json"]) == 0
    kin = json.loads(capsys.readouterr().out)
    assert kin["metrics"]["robot"] == "kinematic" and rec["metrics"]["robot"] == "sim"
    for key in ("pose_error_m", "mu"):
        assert kin["metrics"][key] == rec["metrics"][key]

    from dressbot.tasks.jacket.report import build_section

    sec = build_section("tiny", out, progress=False)
    reached = [m for m, d in sec.summary["jacket"]["over_studies"]["by_mode"].items()
               if d["effort"]["median"] is not None]
    assert sec.key == "jacket" and len(sec.rows) == 4 + 2 + len(reached)
    assert sec.summary["table2"][0]["accuracy"] == pytest.approx(sec.rows[0].ours_value)
    # the second bench run reuses the forests of the first (same content hash) with the same accuracy
    assert all(r["forest_cached"] for r in sec.summary["table2"])
    assert [r["accuracy"] for r in sec.summary["table2"]] == [r["accuracy"] for r in data["table2"]]


def test_run_without_bench_fails_clearly(tmp_path, capsys):
    assert main(["jacket", "run", "--out", str(tmp_path)]) == 1
    assert "bench" in capsys.readouterr().err

"""``dressbot shoe`` commands: scripted assist, TLX scoring, and the tiny study (slow)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dressbot.cli.main import main
from dressbot.core.errors import InputError
from dressbot.tasks.shoe.tlx import score

SCRIPT = """# one delivery with an adjustment
begin
take the blue shoe
yes
dress me
yes
extend
move forward
yes
wait 1
stop
stop
that's ok
yes
"""


def test_assist_script_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = tmp_path / "s.txt"
    script.write_text(SCRIPT, encoding="utf-8")
    db = tmp_path / "p.db"
    args = ["shoe", "assist", "--robot", "kinematic", "--script", str(script), "--user", "ana", "--store", str(db),
            "--json"]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["state"] == "finish" and out["delivered"] == ["blue"] and out["holding"] is None
    assert out["profile"]["adjusted"] and out["profile"]["d_xy_m"] < 0.4
    # the next session of the same user starts with the stored offset
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["profile"]["d_xy_m"] < out["profile"]["d_xy_m"]


def test_assist_text_first_contact(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """A new user: told what to say first, the task's states (idle, not abort), a clear reply to an early
    "stop", and read-backs that wait for yes/no."""
    lines = iter(["stop", "begin", "take the red shoe", "no", "q"])
    monkeypatch.setattr("builtins.input", lambda prompt="": next(lines))
    assert main(["shoe", "assist", "--robot", "kinematic", "--text", "--silent"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "robot: hello, I am the shoe assistant. Say begin to start"
    assert out[1].endswith("] idle (say begin)") and out[2] == "first say: begin"
    shown = [ln.split("-> ", 1)[1] for ln in out if "-> " in ln]
    assert shown == ["idle (say begin)", "stop (waiting for an instruction)",
                     "stop (waiting for an instruction), waiting for yes or no", "stop (waiting for an instruction)"]
    said = [ln.removeprefix("robot: ") for ln in out if ln.startswith("robot: ")]
    assert said[1:] == ["I am not moving. Say begin to start", "ready to help", "the red shoe, shall I take it?",
                        "OK, I will not do it"]


def test_assist_stores_the_read_back_policy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.tasks.shoe.dialogue import ConfirmationPolicy, load_policy
    from dressbot.usermodel.store import ProfileStore

    script = tmp_path / "s.txt"
    script.write_text("begin\n", encoding="utf-8")
    db = tmp_path / "p.db"
    base = ["shoe", "assist", "--robot", "kinematic", "--script", str(script), "--store", str(db)]
    assert main([*base, "--user", "ana", "--skip-confirmation-above", "0.9"]) == 0
    assert "skip above a recognition confidence of 0.9" in capsys.readouterr().out
    assert load_policy(ProfileStore(db), "ana") == ConfirmationPolicy(0.9)
    assert main([*base, "--skip-confirmation-above", "0.9"]) == 1  # no user to store it for
    assert "needs --user" in capsys.readouterr().err
    assert main([*base, "--user", "ana", "--skip-confirmation-above", "lots"]) == 1
    assert main([*base, "--user", "ana", "--skip-confirmation-above", "never"]) == 0
    assert load_policy(ProfileStore(db), "ana") == ConfirmationPolicy(None)


def test_assist_bad_script_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    script = tmp_path / "s.txt"
    script.write_text("begin\npoint purple\n", encoding="utf-8")
    assert main(["shoe", "assist", "--robot", "kinematic", "--script", str(script)]) == 1
    assert "s.txt:2: point" in capsys.readouterr().err


@pytest.mark.parametrize("flags,robot", [([], "sim"), (["--robot", "kinematic"], "kinematic"),
                                         (["--sim"], "sim"), (["--robot", "mujoco"], "mujoco")])
def test_robot_flag_and_its_aliases(flags: list[str], robot: str) -> None:
    import argparse

    from dressbot.tasks.shoe.backends import robot_choice
    from dressbot.tasks.shoe.cli import register

    parser = argparse.ArgumentParser()
    register(parser)
    for cmd in ("assist", "study"):
        if cmd == "study" and "--sim" in flags:
            continue
        args = parser.parse_args([cmd, *flags])
        if cmd == "study" and not flags:  # the study's default is the profile's robot (quick: kinematic)
            assert args.robot is None
            continue
        assert args.robot == robot and robot_choice(args.robot) in ("sim", "kinematic")
    assert robot_choice("mujoco") == "sim"
    with pytest.raises(InputError, match="robot"):
        robot_choice("baxter")


def test_tlx_scoring(capsys: pytest.CaptureFixture[str]) -> None:
    assert score([10, 20, 30, 40, 50, 60]).workload == pytest.approx(35.0)
    with pytest.raises(InputError):
        score([10, 20])
    with pytest.raises(InputError):
        score([10, 20, 30, 40, 50, 160])
    assert main(["shoe", "tlx", "--answers", "0,0,0,100,100,100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["workload"] == pytest.approx(50.0)


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """``dressbot shoe study --profile tiny --json`` run once: its directory and its printed summary. The
    report-section test builds its section from the same directory, where the study resumes from the
    streamed trials (same seed, profile, workers and stores: the same trial ids) instead of running the
    same tiny study a second time."""
    import contextlib
    import io

    out_dir = tmp_path_factory.mktemp("shoe_tiny")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["shoe", "study", "--profile", "tiny", "--out", str(out_dir), "--json", "--no-progress",
                     "--workers", "2"])
    assert code == 0
    return out_dir, json.loads(printed.getvalue())


@pytest.mark.slow
def test_tiny_study_json(tiny_study: tuple[Path, dict]) -> None:
    tmp_path, out = tiny_study
    assert 0.0 <= out["success_rate"] <= 1.0
    for g in ("1", "2", "2e"):
        for mod in ("speech", "pointing"):
            v = out["groups"][g][mod]
            # a trial lasts > 10 s unless the robot's monitor stopped it (then it ends at the stop)
            assert v["trials"] == 1 and v["time_all_s"] > 0.0 and v["corrections"] >= 0
            assert v["time_s"] is None if v["completed"] == 0 else v["time_s"] > 10.0  # completed trials only
    assert "anova" in out
    for f in ("summary.json", "trials.csv", "comparison.md", "fig9_corrections.png", "fig10_time.png",
              "profiles.sqlite3"):
        assert (tmp_path / f).exists(), f
    from dressbot.usermodel.store import ProfileStore

    assert ProfileStore(tmp_path / "profiles.sqlite3").users("shoe") == ["P02"]  # group 2 personalised


@pytest.mark.slow
def test_report_section_tiny(tiny_study: tuple[Path, dict]) -> None:
    from dressbot.experiments.runner import load_records
    from dressbot.tasks.shoe.report import build_section

    study_dir, _ = tiny_study
    n_trials = len(load_records(study_dir / "trials.jsonl"))
    sec = build_section("tiny", study_dir, progress=False)
    assert len(load_records(study_dir / "trials.jsonl")) == n_trials  # the study's trials, not re-run
    assert sec.key == "shoe" and len(sec.rows) >= 4
    assert sec.rows[0].ours_value == sec.summary["success_rate"]

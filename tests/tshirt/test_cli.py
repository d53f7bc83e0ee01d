"""``dressbot tshirt teach | learn | run`` round trip and clear errors."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from dressbot.cli.main import main


def test_teach_learn_run_round_trip(tmp_path, capsys):
    demo = tmp_path / "demo.csv"
    skill = tmp_path / "dmp.json"
    assert main(["tshirt", "teach", "--out", str(demo)]) == 0
    capsys.readouterr()
    assert main(["tshirt", "learn", str(demo), "--out", str(skill)]) == 0
    err = capsys.readouterr().err
    assert "weights by LWR" in err and err.count(" mm") >= 6  # RMS, max, forcing RMSE per arm, with units
    data = json.loads(skill.read_text())
    assert set(data["dmps"]) == {"left", "right"}
    assert {d["params"]["regression"] for d in data["dmps"].values()} == {"lwr"}  # seed 001's fit by default
    lstsq = tmp_path / "lstsq.json"
    assert main(["tshirt", "learn", str(demo), "--out", str(lstsq), "--fit", "lstsq"]) == 0
    assert "weights by least squares" in capsys.readouterr().err
    assert {d["params"]["regression"] for d in json.loads(lstsq.read_text())["dmps"].values()} == {"least_squares"}
    pics = tmp_path / "pics"
    assert main(["tshirt", "run", "--skill", str(skill), "--inclination", "0", "--json", "--out", str(pics)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is True
    # trajectories, force profile, filmstrip, animation, episode
    names = sorted(p.rsplit("_", 1)[-1] for p in out["pictures"])
    assert names == ["+0deg.episode.npz", "+0deg.gif", "filmstrip.png", "forces.png", "trajectories.png"]
    assert all((pics / p.rsplit("/", 1)[-1]).stat().st_size > 1000 for p in out["pictures"])
    # the episode replays in the viewer (as each system's, tests/viewer/test_viewer_systems.py)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "viewer"))
    from _replay import replays

    from dressbot.experiments.episode import load_episode

    replays(load_episode(pics / "run_0_+0deg.episode.npz"), "T-shirt trial seed 0",
            {"reach the fingers (position control)", "DMP clothing trajectory"})
    # one time base: seconds since the start of dressing, for the events, the clothing part and the peaks
    assert out["time_base"].startswith("s since the start of dressing")
    assert out["clothing_start_s"] == 3.0 and out["end_s"] > out["clothing_start_s"]
    times = [t for t, _, _ in out["events"]] + list(out["peak_force_at_s"].values())
    assert all(0.0 <= t <= out["end_s"] + 0.02 for t in times)
    entered = [t for t, e, _ in out["events"] if e.endswith("_entered")]
    assert entered and all(t >= out["clothing_start_s"] - 0.5 for t in entered)  # at the fingertips


def test_bad_files_give_one_line_errors(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("hello\n")
    assert main(["tshirt", "learn", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "not a dressbot T-shirt demonstration" in err and "Traceback" not in err
    bad_skill = tmp_path / "bad.json"
    bad_skill.write_text("{}")
    assert main(["tshirt", "run", "--skill", str(bad_skill)]) == 1
    assert "not a dressbot T-shirt skill" in capsys.readouterr().err

"""Each system's ``run`` episode loads and replays in the viewer (no browser): a short real trial of glove,
shoe (``shoe assist --script``) and jacket recorded as its ``run`` command records it, then played through
the app (``_replay.replays``). The T-shirt's is replayed in ``tests/tshirt/test_cli.py``, whose ``tshirt
run`` writes it (a second T-shirt trial here would cost ~15 s)."""

from __future__ import annotations

from pathlib import Path

import pytest
from _replay import replays as _replays

import dressbot.sim  # noqa: F401  (GL backend before mujoco renders)
from dressbot.experiments.episode import load_episode

pytest.importorskip("viser")


def test_glove_run_episode_replays(tmp_path: Path) -> None:
    from dataclasses import replace

    from dressbot.cli.main import main
    from dressbot.tasks.glove import config as glove_config

    real = glove_config.GloveTaskConfig
    # one primitive only (seed 3: one pull succeeds), so the trial stays short
    short = lambda **kw: replace(real(**kw), max_primitives=1)  # noqa: E731
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(glove_config, "GloveTaskConfig", short)
        assert main(["glove", "run", "--seed", "3", "--out", str(tmp_path)]) == 0
    ep = load_episode(tmp_path / "run_3.episode.npz")
    _replays(ep, "glove trial seed 3", {"pulling on wrist"})
    assert ep.primitive_idx.max() >= 0 and ep.camera_names == ["glove_torso"]


def test_shoe_assist_script_episode_replays(tmp_path: Path) -> None:
    from dressbot.cli.main import main

    script = tmp_path / "take.txt"
    script.write_text("begin\ntake the blue shoe\nyes\n", encoding="utf-8")
    assert main(["shoe", "assist", "--script", str(script), "--store", str(tmp_path / "p.sqlite3"),
                 "--out", str(tmp_path), "--silent"]) == 0
    ep = load_episode(tmp_path / "assist_take_0.episode.npz")
    _replays(ep, "shoe assist (take, seed 0)", {"pick"})
    assert ep.meta["clock"] == "session"


def test_jacket_run_episode_replays(tmp_path: Path) -> None:
    from dressbot.experiments.filmstrip import record_scenes, write_trial_pictures
    from dressbot.tasks.jacket.report import FILMSTRIP, ending, garment_label
    from dressbot.tasks.jacket.trial import TrialConfig, run_trial

    # as ``jacket run`` records it (the CLI needs a trained forest; naive placement with the true labels not)
    holder: list = []
    with record_scenes(FILMSTRIP, label=lambda: garment_label(holder[0].world) if holder else "") as film:
        holder.append(film)
        res = run_trial(3, TrialConfig(mode="naive", right_limitation=0.0, oracle_labels=True, robot="sim"),
                        None, None, None)
    pics = write_trial_pictures(film, tmp_path, "run_naive_0_3", "jacket trial naive, limitation 0, seed 3",
                                ending(res), events=res.events)
    _replays(load_episode(pics.extra["episode"]), "jacket trial naive, limitation 0, seed 3", set())

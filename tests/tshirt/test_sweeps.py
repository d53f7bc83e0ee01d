"""The profiles' sweeps: which run at the same time in ``run_bench``, with which seeds, robots and streams."""

from __future__ import annotations

from dataclasses import replace

from dressbot.tasks.tshirt.experiments import DEV_SEED, HELD_OUT_SEED, PROFILES, _sweeps


def test_quick_runs_the_paper_sweep_and_its_held_out_and_kinematic_twins() -> None:
    cfg = PROFILES["quick"]["sweep"]
    sweeps = _sweeps(PROFILES["quick"], cfg, "sim")
    assert list(sweeps) == ["dev", "held_out", "kinematic", "kinematic_held_out"]
    assert [(c.robot, c.seed, c.orientation) for c in sweeps.values()] == [
        ("sim", DEV_SEED, "demo"), ("sim", HELD_OUT_SEED, "demo"),
        ("kinematic", DEV_SEED, "demo"), ("kinematic", HELD_OUT_SEED, "demo")]
    # everything else is the profile's protocol (6 per angle, 5 deg steps)
    assert {replace(c, robot="sim", seed=DEV_SEED) for c in sweeps.values()} == {cfg}


def test_full_adds_the_quaternion_sweep_and_tiny_runs_one() -> None:
    full = _sweeps(PROFILES["full"], PROFILES["full"]["sweep"], "sim")
    assert list(full) == ["dev", "held_out", "quaternion", "kinematic", "kinematic_held_out"]
    assert full["quaternion"].orientation == "quaternion_dmp" and full["quaternion"].seed == DEV_SEED
    assert list(_sweeps(PROFILES["tiny"], PROFILES["tiny"]["sweep"], "sim")) == ["dev"]
    # a kinematic bench has no kinematic ablation of itself
    kin = replace(PROFILES["quick"]["sweep"], robot="kinematic")
    assert list(_sweeps(PROFILES["quick"], kin, "kinematic")) == ["dev", "held_out"]

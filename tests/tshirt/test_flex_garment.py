"""``--garment flex`` plumbing of the T-shirt task: CLI, scenario, bench specs, the garment handed over; and
one flex T-shirt trial at low resolution (slow)."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.core.rng import substream
from dressbot.garments.flex.shirt import FlexShirtSpec, FlexTShirtCoupling
from dressbot.garments.tshirt import TShirtGarment, sample_tshirt_params
from dressbot.tasks.tshirt.cli import register
from dressbot.tasks.tshirt.execution import hand_over_tshirt
from dressbot.tasks.tshirt.experiments import SweepConfig, sweep_specs, trial_fn
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.scene import open_setup
from dressbot.tasks.tshirt.system import TShirtScenario


def test_the_cli_and_the_scenario_default_to_the_reduced_order_shirt() -> None:
    parser = argparse.ArgumentParser()
    register(parser)
    assert parser.parse_args(["run"]).garment == TShirtScenario().garment_model == "reduced"
    assert parser.parse_args(["run", "--garment", "flex"]).garment == "flex"
    assert parser.parse_args(["bench", "--garment", "flex"]).garment == "flex"
    with pytest.raises(InputError, match="garment_model"):
        replace(TShirtScenario(), garment_model="cloth").validate()  # type: ignore[arg-type]


def test_bench_specs_carry_the_garment_only_for_flex() -> None:
    flex = sweep_specs([0.0], SweepConfig(trials_per_angle=2, garment="flex"))
    assert [s.params["garment"] for s in flex] == ["flex", "flex"]
    reduced = sweep_specs([0.0], SweepConfig(trials_per_angle=2))
    assert all("garment" not in s.params for s in reduced)
    assert [s.seed for s in flex] == [s.seed for s in reduced]  # the same trials, another garment


@pytest.mark.parametrize(("model", "cls"), [("reduced", TShirtGarment), ("flex", FlexTShirtCoupling)])
def test_the_chosen_shirt_is_registered_with_the_world_and_held_by_both_grippers(model, cls) -> None:
    sc = TShirtScenario()
    setup = open_setup("kinematic", sc, 0.0, 3)
    try:
        m = Mannequin(0.0, sc.mannequin)
        g = hand_over_tshirt(setup.robot, sample_tshirt_params(sc.garment, substream(3, "garment")), m, model)
        assert isinstance(g, cls) and all(g.holds(a) for a in ARMS)
        fz = []
        for _ in range(100):
            for arm in ARMS:
                setup.robot.arm(arm).command_joint_velocities(np.zeros(7))
            setup.robot.step()
            fz.append([setup.robot.sim.true_external_force(a)[2] for a in ARMS])
        assert {g.armholes[a].state.state for a in ARMS} == {"approach"}
        # the hanging shirt: each still gripper carries half its weight (the flex sleeve swinging a little)
        half_n = 0.5 * sc.garment.mass_kg * 9.81
        assert np.median(fz[50:], axis=0) == pytest.approx([-half_n, -half_n], rel=0.25)
    finally:
        setup.robot.close()


@pytest.mark.slow
def test_a_flex_tshirt_trial_runs_end_to_end_at_low_resolution(monkeypatch) -> None:
    import dressbot.garments.flex.shirt as shirt

    monkeypatch.setattr(shirt, "DEFAULT_SHIRT_SPEC", FlexShirtSpec(n_around=8, n_along=3))
    from dressbot.experiments.runner import TrialSpec
    from dressbot.tasks.tshirt.experiments import EXPERIMENT

    r = trial_fn(TrialSpec(EXPERIMENT, "demo", 3, {"relative_deg": 0.0, "orientation": "demo", "robot": "sim",
                                                   "garment": "flex"}))
    fl = r.metrics["flex"]
    assert fl["vertices"] == 2 * 8 * 3 and fl["diverged"] == "" and fl["cloth_real_time_factor"] > 0
    # the outcome is read from the cloth: each arm's armhole state is one of the trial's outcome classes
    assert set(r.metrics["outcome"]) == set(ARMS)
    assert all(o in ("success", "stuck_on_arm", "stuck_on_hand", "approach", "caught_fingers", "missed", "dropped")
               for o in r.metrics["outcome"].values())
    assert r.success == all(o == "success" for o in r.metrics["outcome"].values())


def test_pictures_draw_the_flex_sleeves_cloth() -> None:
    from dressbot.experiments.filmstrip import CLOTH_EDGE_M, garment_shapes

    sc = TShirtScenario()
    setup = open_setup("sim", sc, 0.0, 3)
    try:
        m = Mannequin(0.0, sc.mannequin)
        g = hand_over_tshirt(setup.robot, sample_tshirt_params(sc.garment, substream(3, "garment")), m, "flex")
        world = setup.robot.world  # type: ignore[attr-defined]
        shapes = garment_shapes(world)
        n, rings = g.spec.n_around, g.spec.n_along
        assert len(shapes) == 2 * (n * rings + n * (rings - 1)) and all(r == CLOTH_EDGE_M for _, _, r, _ in shapes)
        # the lines are the cloth's edges where the cloth is (world frame): every end is a cloth vertex
        verts = g.cloth.vertices_world()
        ends = np.array([a for a, _, _, _ in shapes])
        assert np.min(np.linalg.norm(ends[:, None] - verts[None], axis=2), axis=1).max() < 1e-9
    finally:
        setup.robot.close()

"""Scene pictures of a trial (experiments.filmstrip): sampling, determinism, drawing, files."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.experiments.filmstrip import (
    ExternalView,
    FilmstripConfig,
    SceneFrame,
    compose,
    evenly_spaced,
    label_from_events,
    record_scenes,
    write_animation,
    write_filmstrip,
)
from dressbot.sim import CameraSpec, MujocoRobot, SceneBuilder, look_at, rotation_tuple

CFG = FilmstripConfig(ExternalView((0.6, 0.0, 1.0), 2.0, 150.0, -20.0), interval_s=0.5, height_px=48,
                      external_width_px=64)
PERIOD_S = 0.02


def _world(seed: int = 0):
    b = SceneBuilder(floor=True)
    b.add_robot("baxter")
    R = look_at((2.0, 0.0, 1.2), (0.5, 0.0, 1.0))
    b.add_camera(CameraSpec("front", (2.0, 0.0, 1.2), rotation_tuple(R), 50.0, width=80, height=40))
    return b.build(seed=seed)


def _drive(robot: MujocoRobot, duration_s: float) -> None:
    """A fixed joint-velocity command on the left arm, one control period at a time."""
    qd = np.array([0.2, -0.1, 0.0, 0.3, 0.0, 0.1, 0.0])
    for _ in range(int(round(duration_s / PERIOD_S))):
        robot.arm("left").command_joint_velocities(qd)
        robot.step()


def test_samples_every_interval_of_simulated_time_and_the_end() -> None:
    with record_scenes(CFG) as rec:
        robot = MujocoRobot(_world(), "baxter", control_period_s=PERIOD_S)
        _drive(robot, 2.1)
    t = np.array([s.time_s for s in rec.samples])
    # first step, then every 0.5 s of world time (0.02 s steps), and the end (2.1 s)
    np.testing.assert_allclose(t, [0.02, 0.52, 1.02, 1.52, 2.02, 2.1], atol=1e-9)
    assert len(rec.forces.t_s) == int(round(2.1 / PERIOD_S)) - 1  # each row waits for the next step


def test_a_world_built_outside_the_block_is_not_followed() -> None:
    with record_scenes(CFG) as rec:
        pass
    MujocoRobot(_world(), "baxter", control_period_s=PERIOD_S).step()
    assert rec.world is None and rec.samples == []


def test_recording_does_not_change_the_trial() -> None:
    """The recorder only copies state: same trajectory and the same wrench estimates, bit for bit."""
    plain = MujocoRobot(_world(seed=3), "baxter", control_period_s=PERIOD_S)
    plain.sim.world.arm("left").set_external_force(np.array([0.0, 0.0, -4.0]))
    _drive(plain, 0.6)
    with record_scenes(CFG) as rec:
        seen = MujocoRobot(_world(seed=3), "baxter", control_period_s=PERIOD_S)
        seen.sim.world.arm("left").set_external_force(np.array([0.0, 0.0, -4.0]))
        _drive(seen, 0.6)
    np.testing.assert_array_equal(plain.sim.world.data.qpos, seen.sim.world.data.qpos)
    np.testing.assert_array_equal(plain.arm("left").estimated_wrench(), seen.arm("left").estimated_wrench())
    true_n, est_n = rec.forces.magnitudes("left")
    np.testing.assert_allclose(true_n, 4.0)
    assert est_n.shape == true_n.shape and np.all(np.isfinite(est_n))


def test_render_draws_garment_shapes_and_lists_the_cameras() -> None:
    with record_scenes(CFG) as rec:
        robot = MujocoRobot(_world(), "baxter", control_period_s=PERIOD_S)
        _drive(robot, 0.1)
    centre = np.array(CFG.view.lookat)
    rec.samples[-1].shapes = [(centre - [0, 0.2, 0], centre + [0, 0.2, 0], 0.05, (1.0, 0.0, 0.0, 1.0))]
    plain, drawn = rec.render([0, len(rec.samples) - 1])
    assert list(drawn.images) == ["external", "front"]
    assert drawn.images["external"].shape == (48, 64, 3)
    assert drawn.images["front"].shape == (48, 96, 3)  # the camera's 2:1 aspect at the strip's height
    px = drawn.images["external"][24, 32].astype(int)  # the lookat point: the capsule's middle
    assert px[0] > 120 and px[1] < 60 and px[2] < 60
    assert not np.array_equal(plain.images["external"][24, 32], drawn.images["external"][24, 32])


def test_files(tmp_path) -> None:
    from PIL import Image

    img = np.zeros((20, 30, 3), dtype=np.uint8)
    frames = [SceneFrame(t, f"state {k}", {"external": img + 40 * k}) for k, t in enumerate((0.0, 1.0, 3.0))]
    png = write_filmstrip(frames, tmp_path / "a.png", "title", columns=2)
    with Image.open(png) as im:
        assert im.width >= 2 * 30 and im.height >= 2 * (20 + 18)
    gif = write_animation(frames, tmp_path / "a.gif", sim_seconds_per_s=4.0, scale=1.0)
    with Image.open(gif) as im:
        assert im.n_frames == 3
        durations = []
        for k in range(3):
            im.seek(k)
            durations.append(im.info["duration"])
    assert durations == [250, 500, 1500]  # 1 s and 2 s of simulated time at 4x, the last frame held
    with pytest.raises(InputError):
        write_filmstrip([], tmp_path / "b.png")
    small = write_animation(frames, tmp_path / "b.gif", max_frames=2, scale=0.5)
    with Image.open(small) as im:
        assert im.n_frames == 2 and im.width == round(compose(frames[0]).shape[1] * 0.5)


def test_labels_and_spacing() -> None:
    events = [(0.2, "select", "pulling on wrist: why"), (5.0, "done", "x"), (5.2, "select", "base_to_tip on ring: y")]
    label_at = label_from_events(events, lambda n, d: d.split(":")[0] if n == "select" else None)
    assert [label_at(t) for t in (0.0, 0.2, 5.1, 9.0)] == ["", "pulling on wrist", "pulling on wrist",
                                                          "base_to_tip on ring"]
    assert evenly_spaced(10, 4) == [0, 3, 6, 9]
    assert evenly_spaced(3, 6) == [0, 1, 2]
    with pytest.raises(InputError):
        FilmstripConfig(CFG.view, interval_s=0.0)


def test_episode_is_an_even_grid_of_the_state_trace_with_mocap_forces_and_small_images(tmp_path) -> None:
    from dressbot.experiments.episode import load_episode
    from dressbot.experiments.filmstrip import write_episode

    b = SceneBuilder(floor=True)
    b.add_robot("baxter")
    R = look_at((2.0, 0.0, 1.2), (0.5, 0.0, 1.0))
    b.add_camera(CameraSpec("front", (2.0, 0.0, 1.2), rotation_tuple(R), 50.0, width=80, height=40))
    b.add_body_xml('<body name="person" mocap="true" pos="1 0 1"><geom type="sphere" size="0.1"/></body>')
    with record_scenes(CFG) as rec:
        world = b.build(seed=0)
        robot = MujocoRobot(world, "baxter", control_period_s=PERIOD_S)
        robot.sim.world.arm("left").set_external_force(np.array([0.0, 2.0, 0.0]))
        for k in range(55):  # 1.1 s; the mocap "person" walks along +y at 0.5 m/s
            world.data.mocap_pos[0] = (1.0, 0.5 * PERIOD_S * (k + 1), 1.0)
            robot.arm("left").command_joint_velocities(np.array([0.2, -0.1, 0.0, 0.3, 0.0, 0.1, 0.0]))
            robot.step()
    rec.trace[3].shapes = [(np.zeros(3), np.ones(3), 0.02, (1.0, 0.0, 0.0, 1.0))]
    frames = rec.render()
    path = write_episode(rec, frames, tmp_path / "a.episode.npz", [(0.5, "select", "x")], {"task": "test"})
    ep = load_episode(path)
    # the trace: every 0.1 s from 0.02 s, and the end (1.1 s); the grid: 0.02 ... 1.12 s in 0.1 s steps
    np.testing.assert_allclose(np.diff(ep.time_s), 0.1, atol=1e-9)
    assert len(ep) == 12 and ep.time_s[0] == pytest.approx(0.02) and ep.time_s[-1] >= 1.1
    np.testing.assert_allclose(ep.qpos[-1], rec.trace[-1].qpos, atol=1e-6)  # the last step: the ending
    np.testing.assert_allclose(ep.qpos[5], rec.trace[5].qpos, atol=1e-6)  # stored as float32
    # the mocap body is followed: 0.5 m/s along y, at 0.52 s it is at y = 0.26 m
    assert ep.mocap_pos is not None and ep.frame(5).mocap_pos[0, 1] == pytest.approx(0.26, abs=1e-6)
    f = ep.frame(5)
    np.testing.assert_allclose(f.forces_n["left"], [0.0, 2.0, 0.0])
    np.testing.assert_allclose(f.force_at_m["left"], rec.trace[5].force_at_m["left"], atol=1e-6)
    assert "garment_0" not in ep.frame(0).segments and "garment_0" in ep.frame(3).segments
    # the world's camera only (the 3-D view is the external view), at the first grid step after each sample
    assert ep.camera_names == ["front"] and list(ep.image_steps("front")) == [0, 5, 10, 11]
    assert ep.image("front", 2).shape == (48, 96, 3) and ep.events == [(0.5, "select", "x")]
    assert ep.view == {"lookat": [0.6, 0.0, 1.0], "distance_m": 2.0, "azimuth_deg": 150.0, "elevation_deg": -20.0}


def test_even_grid_holds_the_state_over_a_gap() -> None:
    from dressbot.experiments.filmstrip import even_grid

    grid, idx = even_grid([0.0, 0.1, 0.2, 0.72, 0.8], 0.1)  # a 0.52 s gap after 0.2 s
    np.testing.assert_allclose(grid, np.arange(9) * 0.1, atol=1e-12)
    assert list(idx) == [0, 1, 2, 2, 2, 2, 2, 2, 4]  # 0.7 s still shows 0.2 s; 0.8 s shows 0.8 s

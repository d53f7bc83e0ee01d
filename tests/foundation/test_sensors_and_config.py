"""Camera depth and projection, scenario config errors, tube mechanics invariants, runner."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from dressbot.core.config import config_from_dict, load_config
from dressbot.core.errors import ConfigError, InputError
from dressbot.sim import CameraSpec, SceneBuilder, look_at, rotation_tuple


def _plane_world(distance_m=1.2):
    b = SceneBuilder()
    eye = (0.0, 0.0, distance_m)
    b.add_camera(
        CameraSpec(
            "down",
            pos=eye,
            R_parent_optical=rotation_tuple(look_at(eye, (0, 0, 0), up=(1, 0, 0))),
            fovy_deg=50.0,
            width=320,
            height=240,
        )
    )
    b.add_body_xml(
        '<body name="marker" pos="0.1 0.05 0.0005"><geom type="box" size="0.01 0.01 0.0005" '
        'rgba="1 0 0 1"/></body>'
    )
    return b.build()


def test_depth_of_a_plane_at_known_distance():
    w = _plane_world(1.2)
    cam = w.camera("down")
    d = cam.depth()
    assert d.shape == (240, 320)
    centre = d[110:130, 150:170]
    np.testing.assert_allclose(centre, 1.2, atol=2e-3)
    # off-centre pixels still read z-depth (not ray length): a plane perpendicular to the axis is flat
    np.testing.assert_allclose(d[20, 20], 1.2, atol=5e-3)


def test_project_deproject_round_trip_and_render_agree():
    w = _plane_world(1.2)
    cam = w.camera("down")
    pts = np.array([[0.1, 0.05, 0.0], [-0.2, 0.1, 0.3], [0.0, 0.0, 0.5]])
    proj = cam.project(pts)
    back = cam.deproject(proj.uv, proj.depth_m)
    np.testing.assert_allclose(back, pts, atol=1e-9)
    # the red marker at (0.1, 0.05) renders where project() says it is
    rgb = cam.rgb().astype(int)
    red = (rgb[..., 0] > 150) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)
    vs, us = np.nonzero(red)
    assert len(us) > 4
    np.testing.assert_allclose([us.mean(), vs.mean()], proj.uv[0], atol=1.0)


def test_deproject_rejects_missing_depth():
    w = _plane_world()
    with pytest.raises(InputError, match="depth"):
        w.camera("down").deproject([[10.0, 10.0]], [0.0])


@dataclass(frozen=True)
class _Cam:
    width: int = 640
    height: int = 480


@dataclass(frozen=True)
class _Scenario:
    name: str = "default"
    friction: float = 0.4
    camera: _Cam = field(default_factory=_Cam)


def test_config_wrong_field_names_it(tmp_path):
    p = tmp_path / "scene.toml"
    p.write_text('name = "x"\n[camera]\nwidht = 320\n')
    with pytest.raises(ConfigError, match=r"camera\.widht: unknown field; valid fields: height, width"):
        load_config(_Scenario, p)


def test_config_wrong_type_names_field():
    with pytest.raises(ConfigError, match="friction: expected a number"):
        config_from_dict(_Scenario, {"friction": "high"})
    cfg = config_from_dict(_Scenario, {"friction": 1, "camera": {"width": 320}})
    assert cfg.friction == 1.0 and cfg.camera.width == 320 and cfg.camera.height == 480


def test_malformed_toml_is_a_clear_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(_Scenario, p)


def test_scenario_toml_builds_world_and_names_bad_field(tmp_path):
    from dressbot.sim.scenario import ScenarioConfig, build_world

    good = tmp_path / "good.toml"
    good.write_text(
        'robot = "wam"\nrobot_pos = [0, 0, 0]\n[[cameras]]\nname = "kinect1"\npos = [0.38, 0.07, 1.16]\n'
        'rpy_deg = [139, 80, 37]\n[[props]]\nname = "platform"\nsize = [0.4, 0.2, 0.01]\npos = [0.6, 0, 0.3]\n'
    )
    cfg = load_config(ScenarioConfig, good)
    w = build_world(cfg)
    # seed 002: Kinect 1 faces downward (its optical axis has a large negative z component)
    assert w.camera("kinect1").T_world_camera[2, 2] < -0.9
    bad = tmp_path / "bad.toml"
    bad.write_text('robot = "wam"\n[[cameras]]\nname = "k"\npos = [0, 0, 1]\nfov = 40\n')
    with pytest.raises(ConfigError, match=r"cameras\[0\]\.fov: unknown field"):
        load_config(ScenarioConfig, bad)
    with pytest.raises(ConfigError, match="robot: 'pr2' is not one of"):
        config_from_dict(ScenarioConfig, {"robot": "pr2"})


def test_world_mjcf_recompiles_to_the_same_model():
    import mujoco

    w = SceneBuilder().add_robot("baxter", pos=(0, 0, 0.93)).build()
    m = mujoco.MjModel.from_xml_string(w.mjcf())
    assert (m.nq, m.nu, m.nbody, m.ngeom) == (w.model.nq, w.model.nu, w.model.nbody, w.model.ngeom)


def test_importing_dressbot_is_light():
    import subprocess
    import sys

    code = "import sys, dressbot, dressbot.core.config; print('mujoco' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False"]


def test_unusable_gl_backend_is_one_clear_error():
    import os
    import subprocess
    import sys

    env = dict(os.environ, MUJOCO_GL="bogus")
    code = "from dressbot.cli.main import main; raise SystemExit(main(['demo', '--out', 'unused']))"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 1
    assert "MUJOCO_GL='bogus'" in proc.stderr and "Traceback" not in proc.stderr


def test_a_camera_on_a_moving_link_follows_it_after_step_and_set_q():
    """A wrist camera (mounted on the gripper tip site) must report the pose of its link now, not at the
    last mj_forward: World updates cameras (mj_camlight) with the kinematics."""
    b = SceneBuilder()
    b.add_robot("baxter")
    b.add_camera(CameraSpec(name="wrist", pos=(0.0, 0.0, 0.05), site="left_gripper_tip", width=64, height=48))
    world = b.build(seed=0)
    try:
        cam, arm = world.camera("wrist"), world.arm("left")

        def expected() -> np.ndarray:
            return world.site_position("left_gripper_tip") + arm.tip_pose().R @ np.array([0.0, 0.0, 0.05])

        q = arm.q() + 0.3
        arm.set_q(q)
        assert np.allclose(cam.T_world_camera[:3, 3], expected(), atol=1e-9)
        arm.command_joint_velocities(np.full(7, 0.2))
        world.step(50)
        assert np.allclose(cam.T_world_camera[:3, 3], expected(), atol=1e-9)
    finally:
        world.close()

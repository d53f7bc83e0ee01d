"""The fast camera renderer gives mujoco.Renderer's images: RGB bit for bit, depth within float32 rounding.

References are computed here with ``mujoco.Renderer`` the way ``SimCamera`` did before it had its own
renderer (RGB with shadows and reflections off; depth through the renderer's float64 linearisation, then
the sensor's clipping and noise), at random arm configurations and random free-camera views.
"""

import mujoco
import numpy as np
import pytest

from dressbot.core.errors import InputError, RenderError
from dressbot.sim import CameraSpec, SceneBuilder, look_at, rotation_tuple
from dressbot.sim.render import CameraRenderer

H, W = 240, 320
EYE = (1.9, 0.0, 1.6)


def _world(seed=0, noise_m=0.0, size=(W, H)):
    b = SceneBuilder()
    b.add_robot("baxter", pos=(0.0, 0.0, 0.93))
    b.add_body_xml(
        '<body name="box" pos="0.7 0.1 0.9"><geom type="box" size="0.05 0.08 0.1" rgba="0.2 0.6 0.9 1"/></body>'
        '<body name="ghost" pos="0.6 -0.3 1.1"><geom type="sphere" size="0.06" rgba="1 0.2 0.2 0.5"/></body>'
    )
    b.add_camera(CameraSpec("cam", pos=EYE, R_parent_optical=rotation_tuple(look_at(EYE, (0.5, 0.0, 1.0))),
                            width=size[0], height=size[1], depth_noise_m=noise_m))
    return b.build(seed=seed)


def _random_pose(w, rng):
    for name in ("left", "right"):
        arm = w.arm(name)
        lo = np.array([j.lower_rad for j in arm.description.joints])
        hi = np.array([j.upper_rad for j in arm.description.joints])
        arm.set_q(rng.uniform(lo, hi))


class _Reference:
    """The old path: one ``mujoco.Renderer`` per image size."""

    def __init__(self, model, height, width):
        self.r = mujoco.Renderer(model, height, width)

    def rgb(self, data, camera, option=None):
        r = self.r
        r.disable_depth_rendering()
        r.update_scene(data, camera=camera, scene_option=option)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return r.render().copy()

    def depth(self, data, camera, option=None):
        r = self.r
        r.enable_depth_rendering()
        r.update_scene(data, camera=camera, scene_option=option)
        d = r.render().copy()
        r.disable_depth_rendering()
        return d

    def sensor_depth(self, cam, rng):
        """The old ``SimCamera.depth``: clip to the range, then seeded noise on the valid pixels."""
        d = self.depth(cam._world.data, cam._cam_id, cam._world._scene_option)
        d[(d >= cam.spec.far_m * 0.999) | (d <= cam.spec.near_m)] = 0.0
        if cam.spec.depth_noise_m > 0:
            valid = d > 0
            d[valid] += rng.normal(0.0, cam.spec.depth_noise_m, size=int(valid.sum())).astype(np.float32)
        return d

    def close(self):
        self.r.close()


def _assert_depth_close(got, ref, rtol=1e-6):
    assert got.dtype == np.float32 and got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=rtol, atol=0.0)


@pytest.fixture(scope="module")
def world():
    w = _world()
    yield w
    w.close()


def test_model_camera_matches_mujoco_renderer_at_random_arm_poses(world):
    cam = world.camera("cam")
    ref = _Reference(world.model, H, W)
    rng = np.random.default_rng(7)
    try:
        for _ in range(4):
            _random_pose(world, rng)
            np.testing.assert_array_equal(cam.rgb(), ref.rgb(world.data, cam._cam_id, world._scene_option))
            got = cam.depth()
            want = ref.sensor_depth(cam, rng)
            _assert_depth_close(got, want)
            assert np.count_nonzero(got) > 0.5 * got.size  # the view is mostly floor and robot
            # the brief's bound, on the raw metric depth (no clipping)
            raw = cam._renderer().depth(world.data, cam._cam_id, world._scene_option)
            np.testing.assert_allclose(raw, ref.depth(world.data, cam._cam_id, world._scene_option), rtol=1e-4)
    finally:
        ref.close()


def test_free_camera_views_match_mujoco_renderer(world):
    r = CameraRenderer(world.model, H, W)
    ref = _Reference(world.model, H, W)
    rng = np.random.default_rng(3)
    try:
        for _ in range(4):
            fc = mujoco.MjvCamera()
            fc.lookat[:] = rng.uniform([0.2, -0.5, 0.6], [0.9, 0.5, 1.4])
            fc.distance = rng.uniform(0.8, 3.5)
            fc.azimuth = rng.uniform(0, 360)
            fc.elevation = rng.uniform(-60, -5)
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            frame = r.rgbd(world.data, fc)
            np.testing.assert_array_equal(frame.rgb, ref.rgb(world.data, fc))
            _assert_depth_close(frame.depth_m, ref.depth(world.data, fc))
    finally:
        r.close()
        ref.close()


def test_full_size_640x480_matches_mujoco_renderer():
    w = _world(size=(640, 480))
    cam = w.camera("cam")
    ref = _Reference(w.model, 480, 640)
    try:
        np.testing.assert_array_equal(cam.rgb(), ref.rgb(w.data, cam._cam_id, w._scene_option))
        _assert_depth_close(cam.depth(), ref.sensor_depth(cam, None))
    finally:
        ref.close()
        w.close()


def test_rgbd_equals_rgb_then_depth_and_noise_follows_the_seed():
    a, b, c = _world(seed=5, noise_m=0.004), _world(seed=5, noise_m=0.004), _world(seed=6, noise_m=0.004)
    try:
        rgb_a, depth_a = a.camera("cam").rgb(), a.camera("cam").depth()
        frame_b = b.camera("cam").rgbd()
        np.testing.assert_array_equal(frame_b.rgb, rgb_a)
        np.testing.assert_array_equal(frame_b.depth_m, depth_a)  # same seed, same noise draw
        depth_c = c.camera("cam").depth()
        valid = depth_a > 0
        assert np.array_equal(valid, depth_c > 0)
        assert not np.array_equal(depth_a, depth_c)  # another seed, another draw
        assert 0.002 < np.std(depth_a[valid] - depth_c[valid]) / np.sqrt(2) < 0.006
        # the noise-free image of the same world is within the noise of the noisy one
        clean = CameraRenderer(a.model, H, W)
        try:
            d0 = clean.depth(a.data, a.camera("cam")._cam_id)
            assert np.abs(depth_a[valid] - d0[valid]).max() < 0.004 * 6
        finally:
            clean.close()
    finally:
        for w in (a, b, c):
            w.close()


def test_images_are_deterministic_and_not_aliased(world):
    cam = world.camera("cam")
    d1, d2 = cam.depth(), cam.depth()
    np.testing.assert_array_equal(d1, d2)
    rgb1 = cam.rgb()
    rgb1[:] = 0  # callers own the arrays: the next frame is unaffected
    d1[:] = -1.0
    assert cam.rgb().any()
    np.testing.assert_array_equal(cam.depth(), d2)


def test_contexts_leave_the_model_unchanged_and_close_cleanly():
    w = _world()
    m = w.model
    before = (m.vis.global_.offwidth, m.vis.global_.offheight, m.vis.quality.offsamples)
    cam = w.camera("cam")
    first = cam.rgbd()
    assert (m.vis.global_.offwidth, m.vis.global_.offheight, m.vis.quality.offsamples) == before
    w.close()
    np.testing.assert_array_equal(cam.rgb(), first.rgb)  # a closed camera opens new contexts
    w.close()
    r = CameraRenderer(m, H, W)
    r.close()
    with pytest.raises(RenderError, match="closed"):
        r.rgb(w.data, 0)


def test_bad_camera_id_is_an_input_error(world):
    r = CameraRenderer(world.model, H, W)
    with pytest.raises(InputError, match="camera"):
        r.update_scene(world.data, world.model.ncam)
    r.close()

"""The analytic capsule renderer against MuJoCo's depth render of the same pose and camera.

Tolerance: the two agree on the hit/miss and part label of >= 99 % of the pixels (differences lie on
silhouette edges, where MuJoCo's rasteriser and the per-pixel-centre ray cast sample differently) and on
depth within 3 mm at the median (MuJoCo tessellates capsules and reads a 24-bit depth buffer).
"""

import os

import numpy as np
import pytest

from dressbot.tasks.jacket.motions import motion_poses
from dressbot.tasks.jacket.topview import (
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    body_mjcf,
    geometry_mjcf,
    topview_user,
)

mujoco = pytest.importorskip("mujoco")


def _mujoco_depth(model, data, cam, segmentation=False):
    """MuJoCo's depth image (H, W) [m] from camera "top", and its geom-id image (or None)."""
    mujoco.mj_forward(model, data)
    try:
        renderer = mujoco.Renderer(model, cam.height, cam.width)
    except Exception as exc:  # no OpenGL backend on this machine
        pytest.skip(f"MuJoCo offscreen rendering unavailable: {exc}")
    try:
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera="top")
        depth = renderer.render().astype(float)
        renderer.disable_depth_rendering()
        seg = None
        if segmentation:
            renderer.enable_segmentation_rendering()
            renderer.update_scene(data, camera="top")
            seg = renderer.render()[..., 0]  # geom id, -1 background
        return depth, seg
    finally:
        renderer.close()


def test_analytic_depth_matches_mujoco_render():
    os.environ.setdefault("MUJOCO_GL", "egl")
    cam = TopViewCameraConfig()
    body = topview_user()
    q = motion_poses("D", 2, body, np.random.default_rng(3))
    caps = body_geometry(body, q)
    ours = TopViewRenderer(cam, floor_z_m=-50.0).render(caps, 0, noise=False)
    model = mujoco.MjModel.from_xml_string(geometry_mjcf(caps, 0, cam))
    data = mujoco.MjData(model)
    depth_mj, seg = _mujoco_depth(model, data, cam, segmentation=True)
    ours_hit = ours.label >= 0
    mj_hit = seg >= 0
    assert (ours_hit == mj_hit).mean() >= 0.99
    both = ours_hit & mj_hit
    assert both.sum() > 20000
    err = np.abs(ours.depth_m[both] - depth_mj[both])
    assert np.median(err) < 0.003
    assert np.quantile(err, 0.99) < 0.02
    # labels: map MuJoCo geom ids to our part labels
    labels = np.concatenate([caps.label, caps.box_label])  # geom order of geometry_mjcf
    mj_label = np.where(mj_hit, labels[np.maximum(seg, 0)], -1)
    assert (mj_label[both] == ours.label[both]).mean() >= 0.99


def test_analytic_depth_matches_mujoco_render_of_the_upper_body_mjcf():
    """The renderer sees exactly the body that ``UpperBody.mjcf`` puts into a MuJoCo scene."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    cam = TopViewCameraConfig()
    body = topview_user("female_5th", right_limitation=0.5)
    q = motion_poses("B", 3, body, np.random.default_rng(5))[1]
    ours = TopViewRenderer(cam, floor_z_m=-50.0).render(body_geometry(body, q), noise=False)
    model = mujoco.MjModel.from_xml_string(body_mjcf(body, cam))
    data = mujoco.MjData(model)
    for name, v in body.qpos_dict(q).items():
        data.qpos[model.joint(name).qposadr[0]] = v
    depth_mj, _ = _mujoco_depth(model, data, cam)
    ours_hit = ours.label >= 0
    mj_hit = (depth_mj > 0) & (depth_mj < 10.0)
    assert (ours_hit == mj_hit).mean() >= 0.99
    both = ours_hit & mj_hit
    assert both.sum() > 20000
    err = np.abs(ours.depth_m[both] - depth_mj[both])
    assert np.median(err) < 0.003
    assert np.quantile(err, 0.99) < 0.02

"""The analytic capsule renderer against MuJoCo's depth render of the same pose and camera.

Tolerance: the two agree on the hit/miss and part label of >= 99 % of the pixels (differences lie on
silhouette edges, where MuJoCo's rasteriser and the per-pixel-centre ray cast sample differently) and on
depth within 3 mm at the median (MuJoCo tessellates capsules and reads a 24-bit depth buffer).
"""

import os

import numpy as np
import pytest

from dressbot.perception.topview_data import (
    ArmRanges,
    TopViewCameraConfig,
    TopViewRenderer,
    UpperBody,
    capsules_mjcf,
    motion_poses,
)

mujoco = pytest.importorskip("mujoco")


def test_analytic_depth_matches_mujoco_render():
    os.environ.setdefault("MUJOCO_GL", "egl")
    cam = TopViewCameraConfig()
    body = UpperBody()
    q = motion_poses("D", 2, ArmRanges(), np.random.default_rng(3))
    caps = body.capsules(q)
    ours = TopViewRenderer(cam, floor_z_m=-50.0).render(caps, 0, noise=False)
    model = mujoco.MjModel.from_xml_string(capsules_mjcf(caps, 0, cam))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    try:
        renderer = mujoco.Renderer(model, cam.height, cam.width)
    except Exception as exc:  # no OpenGL backend on this machine
        pytest.skip(f"MuJoCo offscreen rendering unavailable: {exc}")
    renderer.enable_depth_rendering()
    renderer.update_scene(data, camera="top")
    depth_mj = renderer.render().astype(float)
    renderer.disable_depth_rendering()
    renderer.enable_segmentation_rendering()
    renderer.update_scene(data, camera="top")
    seg = renderer.render()[..., 0]  # geom id, -1 background
    renderer.close()
    ours_hit = ours.label >= 0
    mj_hit = seg >= 0
    assert (ours_hit == mj_hit).mean() >= 0.99
    both = ours_hit & mj_hit
    assert both.sum() > 20000
    err = np.abs(ours.depth_m[both] - depth_mj[both])
    assert np.median(err) < 0.003
    assert np.quantile(err, 0.99) < 0.02
    # labels: map MuJoCo geom ids to our part labels
    mj_label = np.where(mj_hit, caps.label[np.maximum(seg, 0)], -1)
    assert (mj_label[both] == ours.label[both]).mean() >= 0.99

"""HSV marker recognition (Table III) on rendered Kinect 1 frames of the seed 002 scene."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.perception.shoes import (
    TABLE_III_HSV,
    ShoeRecognitionConfig,
    available_shoes,
    classify_hsv,
    recognize_markers,
)
from dressbot.tasks.shoe.scene import MARKER_PAINT_HSV, build_scene


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    s = build_scene(seed=0)
    s.world.step(100)  # shoes settle on the platform
    return s


def _detect(scene):  # type: ignore[no-untyped-def]
    cam = scene.world.camera("kinect1")
    cfg = ShoeRecognitionConfig(platform_h_m=scene.scene.platform_h_m, marker_height_m=scene.scene.ribbon_height_m)
    return recognize_markers(cam.rgb(), cam.depth(), cam.K, scene.T_robot_camera("kinect1"), cfg)


def test_paint_lies_inside_table_iii() -> None:
    for color, (h, s, v) in MARKER_PAINT_HSV.items():
        (h0, h1), (s0, s1), (v0, v1) = TABLE_III_HSV[color]
        assert h0 <= h <= h1 and s0 <= s <= s1 and v0 <= v <= v1


def test_all_four_rendered_markers_within_one_centimetre(scene) -> None:  # type: ignore[no-untyped-def]
    det = _detect(scene)
    truth = scene.marker_positions_robot()
    assert set(det) == {"blue", "red", "green", "yellow"}
    for color, d in det.items():
        assert np.linalg.norm(d.p_robot - truth[color]) < 0.01, color
        assert d.on_platform and d.n_pixels > 50


def test_lifted_shoe_is_unavailable(scene) -> None:  # type: ignore[no-untyped-def]
    w = scene.world
    jid = w.model.joint("shoe_blue_free").qposadr[0]
    saved = w.data.qpos.copy()
    w.data.qpos[jid + 2] += 0.25  # held 25 cm above the platform
    import mujoco

    mujoco.mj_forward(w.model, w.data)
    try:
        det = _detect(scene)
        assert "blue" not in available_shoes(det)
        assert {"red", "green", "yellow"} <= set(available_shoes(det))
    finally:
        w.data.qpos[:] = saved
        mujoco.mj_forward(w.model, w.data)


def test_no_false_markers_on_a_grey_image() -> None:
    img = np.full((48, 64, 3), 128, np.uint8)
    assert not any(m.any() for m in classify_hsv(img).values())

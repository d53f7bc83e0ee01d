"""Reference frames for the browser tests: what MuJoCo renders of an episode's scene from the page's camera
(with segmentation masks of the robot and the person), and where objects are in a screenshot (from hiding them)."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence
from typing import Any

import mujoco
import numpy as np

#: a pixel belongs to an object when hiding the object changes any channel by more than this (0-255)
DIFF_LEVEL = 40


def bodies_under(model: mujoco.MjModel, root_names: Sequence[str]) -> list[int]:
    """Ids of the bodies whose root body (the child of the world body they hang from) is one of ``root_names``."""
    roots = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in root_names}
    return [b for b in range(1, model.nbody) if int(model.body_rootid[b]) in roots]


def mujoco_masks(model: mujoco.MjModel, qpos: np.ndarray, mocap_pos: np.ndarray | None,
                 mocap_quat: np.ndarray | None, view: dict[str, Any], height: int, width: int,
                 groups: Sequence[Sequence[int]]) -> tuple[np.ndarray, list[np.ndarray]]:
    """MuJoCo's RGB image (H, W, 3) of the scene at ``qpos`` from the free camera ``view`` (the page's initial
    camera), and one (H, W) bool mask per group of body ids: where MuJoCo's segmentation render shows a geom
    of those bodies (the front-most geom of each pixel)."""
    m = copy.deepcopy(model)
    m.vis.global_.offwidth, m.vis.global_.offheight = max(width, 640), max(height, 480)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    if mocap_pos is not None and m.nmocap:
        d.mocap_pos[:], d.mocap_quat[:] = mocap_pos, mocap_quat
    mujoco.mj_kinematics(m, d)
    mujoco.mj_camlight(m, d)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = np.asarray(view["lookat"], float)
    cam.distance, cam.azimuth, cam.elevation = view["distance_m"], view["azimuth_deg"], view["elevation_deg"]
    with mujoco.Renderer(m, height, width) as r:
        r.update_scene(d, cam)
        rgb = r.render().copy()
        r.enable_segmentation_rendering()
        r.update_scene(d, cam)
        seg = r.render()
    geom = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
    body_of = np.append(m.geom_bodyid, -1)  # index -1: no geom
    body = body_of[geom]
    return rgb, [np.isin(body, np.asarray(list(g), int)) & (geom >= 0) for g in groups]


def object_mask(full: np.ndarray, without: np.ndarray) -> np.ndarray:
    """(H, W) bool: where an image changes when an object is hidden."""
    return np.abs(full.astype(int) - without.astype(int)).max(axis=-1) > DIFF_LEVEL


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks (0 when both are empty)."""
    union = int((a | b).sum())
    return int((a & b).sum()) / union if union else 0.0


def settled(shoot: Callable[[], np.ndarray], timeout_s: float = 30.0, still_px: int = 200) -> np.ndarray:
    """Screenshots until two in a row differ in fewer than ``still_px`` pixels (the page stopped changing)."""
    deadline = time.monotonic() + timeout_s
    last = shoot()
    while time.monotonic() < deadline:
        time.sleep(0.7)
        now = shoot()
        if int(object_mask(now, last).sum()) < still_px:
            return now
        last = now
    return last

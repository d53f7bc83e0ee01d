"""Shared helpers of the human-model tests: compile a body with raw MuJoCo and read its sites."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from dressbot.humans._tree import wrap_mujoco


def compile_body(xml: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(wrap_mujoco(xml))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def mujoco_sites(model: mujoco.MjModel, data: mujoco.MjData, prefix: str) -> dict[str, np.ndarray]:
    out = {}
    for i in range(model.nsite):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i)
        if name.startswith(prefix):
            out[name[len(prefix) :]] = data.site_xpos[i].copy()
    return out


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)

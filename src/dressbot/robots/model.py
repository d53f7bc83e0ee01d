"""Compiled stand-alone MuJoCo models of the robots (base frame = model origin), shared and cached."""

from __future__ import annotations

from functools import lru_cache

import mujoco

from dressbot.robots.description import get_robot


@lru_cache(maxsize=4)
def robot_model(robot: str) -> mujoco.MjModel:
    """The stand-alone model of ``robot`` (``"baxter"``/``"wam"``); treat it as read-only."""
    return mujoco.MjModel.from_xml_string(get_robot(robot).mjcf())

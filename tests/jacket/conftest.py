"""Shared fixtures of the jacket / top-view perception tests."""

import numpy as np
import pytest

from dressbot.perception.body_parts import ColourLabeller, estimate_head_axis
from dressbot.perception.topview_data import BODY_SIZES, TopViewCameraConfig, TopViewRenderer, UpperBody


@pytest.fixture(scope="session")
def camera():
    return TopViewCameraConfig()


@pytest.fixture(scope="session")
def labeller():
    return ColourLabeller()


@pytest.fixture(scope="session")
def heads(camera):
    r = TopViewRenderer(camera)
    K, T = camera.K(), camera.T_robot_camera()
    return {name: estimate_head_axis(r.render(UpperBody(bs).capsules(np.zeros((1, 8))), noise=False).depth_m,
                                     K, T) for name, bs in BODY_SIZES.items()}

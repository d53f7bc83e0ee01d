"""Shared fixtures of the top-view perception tests (the jacket's camera, colour labeller, head filters)."""

import pytest

from dressbot.perception.body_parts import ColourLabeller, estimate_head_axis
from dressbot.tasks.jacket.topview import (
    BODY_SIZE_NAMES,
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    topview_user,
)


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
    out = {}
    for name in BODY_SIZE_NAMES:
        body = topview_user(name)
        frame = r.render(body_geometry(body, body.neutral_q()[None]), noise=False)
        out[name] = estimate_head_axis(frame.depth_m, K, T)
    return out

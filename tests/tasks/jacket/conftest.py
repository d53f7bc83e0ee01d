"""Shared fixtures of the jacket task tests."""

import pytest

from dressbot.tasks.jacket.topview import TopViewCameraConfig


@pytest.fixture(scope="session")
def camera():
    return TopViewCameraConfig()

"""A kinematically driven (mocap) body, e.g. a person's foot, moved through the world's public API."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.core.transforms import rot_z
from dressbot.sim.world import SceneBuilder

FOOT_XML = ('<body name="foot" mocap="true" pos="0 0 1"><geom type="capsule" fromto="0 0 0 0.2 0 0" '
            'size="0.04" contype="0" conaffinity="0"/></body>'
            '<body name="box" pos="1 0 1"><freejoint/><geom type="box" size="0.05 0.05 0.05" mass="0.1"/></body>')


def _world():
    return SceneBuilder(floor=False).add_body_xml(FOOT_XML).build(seed=0)


def test_set_mocap_pose_moves_the_body_at_the_next_step():
    w = _world()
    R = rot_z(0.7)
    w.set_mocap_pose("foot", (0.3, -0.2, 0.5), R)
    cmd = w.mocap_pose("foot")
    np.testing.assert_allclose(cmd.p, (0.3, -0.2, 0.5), atol=0)
    np.testing.assert_allclose(cmd.R, R, atol=1e-12)
    w.step()
    pose = w.body_pose("foot")
    np.testing.assert_allclose(pose.p, (0.3, -0.2, 0.5), atol=1e-12)
    np.testing.assert_allclose(pose.R, R, atol=1e-12)
    w.set_mocap_pose("foot", (0.0, 0.0, 0.2))  # orientation kept
    w.step()
    np.testing.assert_allclose(w.body_pose("foot").R, R, atol=1e-12)
    w.close()


def test_a_body_that_is_not_mocap_is_an_error():
    w = _world()
    for name in ("box", "no_such_body"):
        with pytest.raises(InputError, match=f"no mocap body '{name}'"):
            w.set_mocap_pose(name, (0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="mocap position"):
        w.set_mocap_pose("foot", (0.0, np.nan, 0.0))
    w.close()

"""Package surface: exports resolve, skeleton read-out of every body, the shared world accepts the bodies."""

from __future__ import annotations

import numpy as np
import pytest

import dressbot.humans as humans
from dressbot.core.errors import InputError
from dressbot.humans import (
    KINECT_JOINTS,
    Hand,
    Mannequin,
    SeatedUser,
    UpperBody,
    skeleton,
)


def test_every_exported_name_resolves():
    for name in humans.__all__:
        assert getattr(humans, name) is not None


def test_kinect_joint_names_are_the_sdk_25():
    assert len(KINECT_JOINTS) == 25 == len(set(KINECT_JOINTS))
    assert KINECT_JOINTS[0] == "SpineBase" and KINECT_JOINTS[20] == "SpineShoulder"
    assert KINECT_JOINTS[24] == "ThumbRight"


@pytest.mark.parametrize("body", [Hand(), Mannequin(), UpperBody(), SeatedUser()], ids=lambda b: type(b).__name__)
def test_skeleton_from_any_body(body):
    sk = skeleton(body)
    assert list(sk) == list(KINECT_JOINTS)
    arr = sk.as_array()
    assert arr.shape == (25, 3)
    tracked = np.array([sk.tracked[k] for k in KINECT_JOINTS])
    # Tracked rows are finite, the others NaN: no silent zeros.
    assert np.all(np.isfinite(arr[tracked])) and np.all(np.isnan(arr[~tracked]))


def test_skeleton_q_only_for_articulated_bodies():
    ub = UpperBody()
    q = ub.sample_q(0)
    np.testing.assert_allclose(skeleton(ub, q)["WristLeft"], ub.joint_positions(q)["left_wrist"])
    with pytest.raises(InputError, match="rigid"):
        skeleton(Hand(), q)


def test_skeleton_transform_to_another_frame():
    sk = skeleton(SeatedUser())
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 3.0)
    moved = sk.transformed(T)
    np.testing.assert_allclose(moved["Head"], sk["Head"] + [1.0, 2.0, 3.0])


def test_bodies_in_the_shared_world_hold_their_pose():
    sim = pytest.importorskip("dressbot.sim")
    user = SeatedUser()
    mq = Mannequin()
    b = sim.SceneBuilder()
    b.add_robot("wam")
    b.add_body_xml(user.mjcf())
    b.add_body_xml(mq.mjcf(collisions=False))
    world = b.build()
    q = user.arm_pose_pointing_at((0.5, -0.2, 0.1), "right").q
    q = user.extend_leg(q, "right", 1.0)
    world.set_joint_positions(user.qpos_dict(q))
    world.step(100)
    for name, p in user.points(q).items():
        np.testing.assert_allclose(world.site_position(user.prefix + name), p, atol=1e-6)
    for name, p in mq.points.items():
        np.testing.assert_allclose(world.site_position(mq.prefix + name), p, atol=1e-9)


def test_params_load_from_config_dicts_and_name_bad_fields():
    from dressbot.core.config import config_from_dict
    from dressbot.core.errors import ConfigError
    from dressbot.humans import MannequinParams, UpperBodyParams

    p = config_from_dict(UpperBodyParams, {"size": "female_5th", "right_arm": {"shoulder_abduction_rad": [0.0, 1.0]}})
    ub = UpperBody(p)
    assert ub.size.stature_m == pytest.approx(1.52)
    np.testing.assert_allclose(ub.joint_ranges()[ub.joint_names.index("right_shoulder_abduction")], [0.0, 1.0])
    m = config_from_dict(MannequinParams, {"inclination_deg": 10, "size": {"shoulder_width_m": 0.4}})
    assert Mannequin(m).measured_inclination_deg("right") == pytest.approx(10.0)
    with pytest.raises(ConfigError, match="inclinaton_deg"):
        config_from_dict(MannequinParams, {"inclinaton_deg": 10})


def test_skeleton_positions_are_read_only():
    sk = skeleton(Mannequin())
    with pytest.raises(ValueError):
        sk["Head"][0] = 0.0

"""The taught gripper orientation (seed 001's teacher): the approach axis pitched down from the arm axis."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.tshirt.teach import gripper_rotation, taught_approach


@pytest.mark.parametrize("pitch_deg", [0.0, 5.0, 20.0])
def test_the_approach_axis_is_the_arm_axis_pitched_down_in_its_vertical_plane(pitch_deg: float) -> None:
    arm = np.array([math.cos(math.radians(20.0)), -math.sin(math.radians(20.0)), 0.0])  # splayed, level
    a = taught_approach(arm, pitch_deg)
    assert np.linalg.norm(a) == pytest.approx(1.0)
    assert math.degrees(math.acos(float(a @ arm))) == pytest.approx(pitch_deg, abs=1e-9)
    assert a[2] == pytest.approx(-math.sin(math.radians(pitch_deg)))  # down, not sideways
    assert float(np.cross(arm, [0.0, 0.0, 1.0]) @ a) == pytest.approx(0.0, abs=1e-12)  # in the vertical plane
    # a point L behind the grasp along the gripper axis (where Baxter's wrist and forearm are) is L sin(pitch)
    # above the limb's line through the grasp
    L = 0.4
    assert float((-L * a)[2]) == pytest.approx(L * math.sin(math.radians(pitch_deg)))
    R = gripper_rotation(a)
    assert np.allclose(R[:, 2], a) and R[2, 0] < 0.0  # gripper x still points down-ish


def test_the_pitch_is_relative_to_an_inclined_arm() -> None:
    inc = math.radians(-10.0)  # the arm's axis rises towards the shoulder at -10 deg inclination
    arm = np.array([math.cos(inc), 0.0, -math.sin(inc)])
    a = taught_approach(arm, 5.0)
    assert math.degrees(math.asin(float(a[2]))) == pytest.approx(10.0 - 5.0)
    with pytest.raises(InputError):
        taught_approach(np.array([0.0, 0.0, 1.0]), 5.0)
    for bad in (90.0, float("nan")):
        with pytest.raises(InputError, match="approach_pitch_deg"):
            taught_approach(arm, bad)

"""Seed 001 mannequin: inclination from the points, straight arms, capsules, MJCF == Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.humans import BodySize, Mannequin, MannequinParams

from .conftest import compile_body, mujoco_sites


@pytest.mark.parametrize("inclination_deg", [-20.0, -5.0, 0.0, 10.0, 25.0, 40.0])
def test_inclination_measured_from_the_points_equals_the_parameter(inclination_deg):
    mq = Mannequin(MannequinParams(inclination_deg=inclination_deg, yaw_rad=0.7, horizontal_angle_deg=12.0))
    for side in ("left", "right"):
        # Independent measurement: elevation of the shoulder -> wrist vector above the xy plane.
        s, w = mq.points[f"{side}_shoulder"], mq.points[f"{side}_wrist"]
        d = w - s
        measured = math.degrees(math.asin(d[2] / np.linalg.norm(d)))
        assert measured == pytest.approx(inclination_deg, abs=1e-9)
        assert mq.measured_inclination_deg(side) == pytest.approx(inclination_deg, abs=1e-9)


def test_arms_are_straight_and_point_towards_the_robot():
    mq = Mannequin(MannequinParams(inclination_deg=10.0))
    for side in ("left", "right"):
        a = mq.arm_points(side)
        u1 = a["elbow"] - a["shoulder"]
        u2 = a["fingertip"] - a["wrist"]
        np.testing.assert_allclose(np.cross(u1, u2), 0.0, atol=1e-12)
        # Default: mannequin at +x facing a robot at the origin; the fingertips are nearer the robot.
        assert np.linalg.norm(a["fingertip"][:2]) < np.linalg.norm(a["shoulder"][:2]) - 0.5
    sz = mq.params.size
    a = mq.arm_points("left")
    assert np.linalg.norm(a["elbow"] - a["shoulder"]) == pytest.approx(sz.upper_arm_length_m)
    assert np.linalg.norm(a["wrist"] - a["elbow"]) == pytest.approx(sz.forearm_length_m)
    assert np.linalg.norm(a["fingertip"] - a["wrist"]) == pytest.approx(sz.hand_length_m)


def test_shoulder_width_and_horizontal_angle():
    size = BodySize(shoulder_width_m=0.40)
    mq = Mannequin(MannequinParams(size=size, horizontal_angle_deg=20.0))
    pl, pr = mq.points["left_shoulder"], mq.points["right_shoulder"]
    assert np.linalg.norm(pl - pr) == pytest.approx(0.40)
    dl = mq.points["left_wrist"] - pl
    dr = mq.points["right_wrist"] - pr
    angle = math.degrees(math.acos(np.dot(dl, dr) / np.linalg.norm(dl) / np.linalg.norm(dr)))
    assert angle == pytest.approx(40.0, abs=1e-9)
    # Outwards: the wrists are further apart than the shoulders.
    assert np.linalg.norm(mq.points["left_wrist"] - mq.points["right_wrist"]) > 0.40


def test_subject_left_is_on_the_subjects_left():
    mq = Mannequin(MannequinParams(yaw_rad=math.pi))  # facing -x: the subject's left is -y
    assert mq.points["left_shoulder"][1] < 0 < mq.points["right_shoulder"][1]


def test_arm_capsules_run_proximal_to_distal():
    mq = Mannequin()
    caps = mq.arm_capsules("right")
    a = mq.arm_points("right")
    np.testing.assert_allclose(caps["upper_arm"].base, a["shoulder"])
    np.testing.assert_allclose(caps["upper_arm"].tip, a["elbow"])
    np.testing.assert_allclose(caps["forearm"].base, a["elbow"])
    np.testing.assert_allclose(caps["hand"].tip, a["fingertip"])
    assert caps["upper_arm"].radius_m > caps["forearm"].radius_m > 0
    assert set(mq.body_capsules()) == {f"{s}_{p}" for s in ("left", "right") for p in ("hand", "forearm", "upper_arm")}


@pytest.mark.parametrize("inclination_deg", [-15.0, 0.0, 30.0])
def test_python_points_equal_mujoco_sites(inclination_deg):
    mq = Mannequin(MannequinParams(inclination_deg=inclination_deg, yaw_rad=2.0, p_world_base=(0.3, -0.2, 0.7)))
    model, data = compile_body(mq.mjcf())
    sites = mujoco_sites(model, data, mq.prefix)
    assert set(sites) == set(mq.points)
    for name, p in mq.points.items():
        np.testing.assert_allclose(sites[name], p, atol=1e-9)


def test_stands_reach_the_floor_and_touch_the_forearms():
    mq = Mannequin(MannequinParams(inclination_deg=20.0))
    model, data = compile_body(mq.mjcf())
    import mujoco

    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "mq_left_stand")
    assert gid >= 0
    half = model.geom_size[gid, 1]
    centre = data.geom_xpos[gid]
    bottom = centre[2] - half - model.geom_size[gid, 0]
    assert bottom == pytest.approx(-mq.params.stand_radius_m, abs=1e-6)  # rod's rounded end at the floor
    a = mq.arm_points("left")
    mid = a["elbow"] + 0.5 * (a["wrist"] - a["elbow"])
    top = centre[2] + half
    assert top == pytest.approx(mid[2] - mq.params.size.forearm_radius_m, abs=1e-9)


def test_skeleton_marks_missing_legs_not_tracked():
    sk = Mannequin().skeleton()
    assert len(sk) == 25
    assert sk.tracked["WristLeft"] and sk.tracked["HipLeft"]
    assert sk.states["HipLeft"].name == "INFERRED"
    for j in ("KneeLeft", "AnkleRight", "FootLeft"):
        assert not sk.tracked[j] and np.all(np.isnan(sk[j]))


def test_bad_inclination_is_rejected():
    with pytest.raises(InputError, match="inclination_deg"):
        MannequinParams(inclination_deg=95.0)


def test_per_arm_inclination_override():
    mq = Mannequin(MannequinParams(inclination_deg=5.0, left_inclination_deg=20.0))
    assert mq.measured_inclination_deg("left") == pytest.approx(20.0)
    assert mq.measured_inclination_deg("right") == pytest.approx(5.0)

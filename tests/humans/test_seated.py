"""Seed 002 seated user: legs, leg extension, pointing helper, foot capsule, MJCF == Python."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.humans import LegRanges, SeatedUser, SeatedUserParams

from .conftest import compile_body, mujoco_sites


def _femur_perpendicular_offset(jp, side):
    """Seed 002 §II-C5: how far the ankle passes the axis perpendicular to the femur at the knee [m]."""
    femur = jp[f"{side}_knee"] - jp[f"{side}_hip"]
    femur = femur / np.linalg.norm(femur)
    return float(np.dot(jp[f"{side}_ankle"] - jp[f"{side}_knee"], femur))


def test_rest_pose_sits_with_feet_on_the_floor():
    user = SeatedUser()
    jp = user.joint_positions()
    pts = user.points()
    for side in ("left", "right"):
        assert jp[f"{side}_knee"][2] == pytest.approx(jp[f"{side}_hip"][2])  # thigh horizontal
        sole_z = user.sole(side)[0][2]
        assert sole_z == pytest.approx(0.0, abs=1e-9)
        assert pts[f"{side}_toe"][2] == pytest.approx(pts[f"{side}_heel"][2])
    # Hips above the seat surface.
    assert jp["right_hip"][2] == pytest.approx(user.seat_height_m + user.params.hip_above_seat_m)


def test_extend_and_withdraw_leg():
    user = SeatedUser()
    withdrawn = user.joint_positions(user.extend_leg(None, "right", 0.0))
    extended = user.joint_positions(user.extend_leg(None, "right", 1.0))
    # Extended: the ankle passes the femur's perpendicular at the knee by more than 0.05 m (seed 002).
    assert _femur_perpendicular_offset(extended, "right") > 0.05
    assert _femur_perpendicular_offset(withdrawn, "right") < 0.05
    # The foot moves towards the robot (forward = -x for the default heading) and the left leg stays.
    assert extended["right_ankle"][0] < withdrawn["right_ankle"][0] - 0.2
    np.testing.assert_allclose(extended["left_ankle"], withdrawn["left_ankle"])
    # Monotone in the amount.
    xs = [user.joint_positions(user.extend_leg(None, "right", a))["right_ankle"][0] for a in np.linspace(0, 1, 6)]
    assert np.all(np.diff(xs) < 0)


def test_knee_limitation_reduces_extension():
    limited = SeatedUser(SeatedUserParams(right_leg=LegRanges(knee_flexion_rad=(math.radians(70), math.radians(135)))))
    q = limited.extend_leg(None, "right", 1.0)
    assert q[limited.joint_names.index("right_knee_flexion")] == pytest.approx(math.radians(70))


@pytest.mark.parametrize("target", [(0.5, -0.2, 0.1), (0.45, 0.4, 0.1), (0.7, 0.0, 0.0), (0.6, 0.25, 0.3)])
def test_pointing_ray_hits_the_target(target):
    user = SeatedUser()
    pose = user.arm_pose_pointing_at(target, "right")
    assert pose.aim_error_rad < 1e-6
    e, w = pose.p_elbow, pose.p_wrist
    u = (w - e) / np.linalg.norm(w - e)
    t = np.asarray(target) - e
    assert np.linalg.norm(t - np.dot(t, u) * u) < 1e-6  # target on the elbow -> wrist line
    assert np.dot(t, u) > 0  # in front of the hand, not behind the elbow
    # Seed 002 eq. (2): the ray meets the plane z = h at the target.
    h = target[2]
    lam = (h - e[2]) / (w[2] - e[2])
    np.testing.assert_allclose(e + lam * (w - e), target, atol=1e-6)
    # Only the pointing arm moved; joint limits respected.
    rest = user.rest_q()
    moved = [n for n, a, b in zip(user.joint_names, pose.q, rest, strict=True) if abs(a - b) > 1e-12]
    assert all(n.startswith("right_") for n in moved)
    lo, hi = user.joint_ranges().T
    assert np.all((pose.q >= lo) & (pose.q <= hi))


@pytest.mark.parametrize("bias_deg", [-10.0, 5.0, 15.0])
def test_pointing_bias_rotates_the_ray_about_the_vertical(bias_deg):
    user = SeatedUser()
    target = np.array([0.5, -0.1, 0.1])
    pose = user.arm_pose_pointing_at(target, "right", azimuth_bias_rad=math.radians(bias_deg))
    assert pose.aim_error_rad < 1e-6
    ray = pose.p_wrist - pose.p_elbow
    to_target = target - pose.p_elbow
    az = math.atan2(ray[1], ray[0]) - math.atan2(to_target[1], to_target[0])
    assert math.degrees(az) == pytest.approx(bias_deg, abs=1e-6)


def test_python_fk_equals_mujoco_sites_for_random_poses(rng):
    user = SeatedUser(SeatedUserParams(movable_platform=True, yaw_rad=2.5, p_world_seat=(0.9, 0.6, 0.0)), prefix="s_")
    model, data = compile_body(user.mjcf())
    assert model.njnt == user.n_joints
    # The compiled model starts seated: qpos0 equals the rest pose.
    np.testing.assert_allclose(
        [model.qpos0[model.joint(n).qposadr[0]] for n in user.mjcf_joint_names], user.rest_q(), atol=1e-12
    )
    for name, p in user.points().items():
        np.testing.assert_allclose(mujoco_sites(model, data, "s_")[name], p, atol=1e-9)
    for _ in range(8):
        q = user.sample_q(rng)
        for name, v in user.qpos_dict(q).items():
            data.qpos[model.joint(name).qposadr[0]] = v
        mujoco.mj_forward(model, data)
        sites = mujoco_sites(model, data, "s_")
        for name, p in user.points(q).items():
            np.testing.assert_allclose(sites[name], p, atol=1e-9)


def test_foot_capsule_and_sole():
    user = SeatedUser()
    q = user.extend_leg(None, "right", 1.0)
    cap = user.foot_capsule("right", q)
    pts = user.points(q)
    np.testing.assert_allclose(cap.base, pts["right_heel"])
    np.testing.assert_allclose(cap.tip, pts["right_toe"])
    assert cap.length_m == pytest.approx(user.size.foot_length_m)
    centre, R, length, width = user.sole("right", q)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.dot(R[:, 0], np.asarray(cap.tip) - np.asarray(cap.base)) > 0.9 * length
    axis = user.shank_axis("right", q)
    assert np.linalg.norm(axis) == pytest.approx(1.0)


def test_skeleton_all_25_tracked_with_subject_sides():
    user = SeatedUser()  # facing -x: the subject's left is -y
    sk = user.skeleton()
    assert len(sk) == 25 and all(sk.tracked.values())
    assert sk["HipLeft"][1] < 0 < sk["HipRight"][1]
    np.testing.assert_allclose(sk["KneeRight"], user.joint_positions()["right_knee"])


def test_bad_arguments():
    user = SeatedUser()
    with pytest.raises(InputError, match="amount"):
        user.extend_leg(None, "right", 1.5)
    with pytest.raises(InputError, match="side"):
        user.extend_leg(None, "centre", 0.5)


def test_pointing_habit_bias_and_scatter():
    from dressbot.humans import PointingHabit

    user = SeatedUser()
    target = np.array([0.5, -0.1, 0.1])
    habit = PointingHabit(
        azimuth_bias_rad=math.radians(8.0), azimuth_noise_rad=math.radians(2.0), elevation_noise_rad=0.0
    )
    rng = np.random.default_rng(7)
    errs = []
    for _ in range(200):
        pose = habit.point(user, target, rng)
        ray = pose.p_wrist - pose.p_elbow
        t = target - pose.p_elbow
        errs.append(math.degrees(math.atan2(ray[1], ray[0]) - math.atan2(t[1], t[0])))
    assert np.mean(errs) == pytest.approx(8.0, abs=0.5)
    assert np.std(errs) == pytest.approx(2.0, rel=0.2)
    # Same seed, same gesture.
    a = habit.point(user, target, 3).q
    b = habit.point(user, target, 3).q
    np.testing.assert_array_equal(a, b)

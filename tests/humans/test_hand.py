"""Mannequin hand (seed 000): landmark geometry, capsules, MJCF == Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.core.transforms import angle_between
from dressbot.humans import FINGERS, HAND_LANDMARKS, Hand, HandParams

from .conftest import compile_body, mujoco_sites

# Buchholz et al. (1992) ratios, written out independently of the module.
BUCHHOLZ = {
    "index": (0.265, 0.143, 0.097),
    "middle": (0.277, 0.170, 0.108),
    "ring": (0.259, 0.165, 0.107),
    "little": (0.206, 0.117, 0.093),
    "thumb": (0.196, 0.158),
}


def test_21_landmarks_in_mediapipe_order():
    hand = Hand()
    assert len(HAND_LANDMARKS) == 21
    assert HAND_LANDMARKS[0] == "wrist" and HAND_LANDMARKS[4] == "thumb_tip" and HAND_LANDMARKS[8] == "index_tip"
    assert HAND_LANDMARKS[20] == "little_tip"
    assert hand.landmark_array.shape == (21, 3)
    assert list(hand.landmarks) == list(HAND_LANDMARKS)


@pytest.mark.parametrize("length", [0.16, 0.189, 0.21])
def test_phalanx_lengths_follow_hand_length(length):
    hand = Hand(HandParams(hand_length_m=length, openness=0.3))
    lm = hand.landmarks
    for f in ("index", "middle", "ring", "little"):
        chain = [lm[f"{f}_{j}"] for j in ("mcp", "pip", "dip", "tip")]
        seg = [np.linalg.norm(b - a) for a, b in zip(chain[:-1], chain[1:], strict=True)]
        np.testing.assert_allclose(seg, np.array(BUCHHOLZ[f]) * length, rtol=1e-9)
    chain = [lm[f"thumb_{j}"] for j in ("mcp", "ip", "tip")]
    seg = [np.linalg.norm(b - a) for a, b in zip(chain[:-1], chain[1:], strict=True)]
    np.testing.assert_allclose(seg, np.array(BUCHHOLZ["thumb"]) * length, rtol=1e-9)


def test_open_hand_has_straight_fingers_and_middle_tip_at_hand_length():
    """Regression (issue 11): ``arccos`` of a unit dot product one ulp below 1 is sqrt(2 eps) = 1.5e-8 rad,
    so an angle bound of 1e-9 failed on exactly straight fingers. The sine of the angle, from the cross
    product, is accurate to a few eps instead; the bound follows from the rounding of the landmarks."""
    hand = Hand(HandParams(openness=1.0))
    lm = hand.landmarks
    eps = np.finfo(float).eps
    p_max_m = max(float(np.max(np.abs(p))) for p in lm.values())
    for f in ("index", "middle", "ring", "little"):
        d1 = lm[f"{f}_pip"] - lm[f"{f}_mcp"]
        d2 = lm[f"{f}_tip"] - lm[f"{f}_dip"]
        n1, n2 = float(np.linalg.norm(d1)), float(np.linalg.norm(d2))
        sin_angle = float(np.linalg.norm(np.cross(d1, d2))) / (n1 * n2)
        # Each landmark coordinate carries <= ~16 roundings at magnitude p_max (a chain of rotations and
        # offsets), so a difference d has relative error <= 2 * 16 eps p_max / |d|; the sine is bounded by
        # the sum of both vectors' errors: ~8e-13 here, so a finger bent by 1e-11 rad would fail.
        assert sin_angle <= 2 * (2 * 16 * eps * p_max_m / min(n1, n2))
    assert np.linalg.norm(lm["middle_tip"] - lm["wrist"]) == pytest.approx(hand.params.hand_length_m, rel=1e-9)


@pytest.mark.parametrize("spread_deg", [0.0, 6.0, 10.0, 15.0])
def test_spread_angle_between_adjacent_fingers(spread_deg):
    hand = Hand(HandParams(spread_deg=spread_deg, rpy_world_hand_rad=(0.3, -0.2, 1.0)))
    lm = hand.landmarks
    dirs = [lm[f"{f}_tip"] - lm[f"{f}_mcp"] for f in ("index", "middle", "ring", "little")]
    for a, b in zip(dirs[:-1], dirs[1:], strict=True):
        assert math.degrees(angle_between(a, b)) == pytest.approx(spread_deg, abs=1e-5)


def test_fist_flexes_the_joints_towards_the_palm():
    open_hand = Hand(HandParams(openness=1.0))
    fist = Hand(HandParams(openness=0.0))
    lm = fist.landmarks
    # PIP flexion of a closed fist is 100 deg: angle between proximal and middle phalanx.
    a = lm["index_pip"] - lm["index_mcp"]
    b = lm["index_dip"] - lm["index_pip"]
    assert math.degrees(angle_between(a, b)) == pytest.approx(100.0, abs=1e-6)
    # The fingertips move to the palm side (-y_H) and towards the wrist.
    R = fist.R_world_hand
    tip_h = R.T @ (lm["index_tip"] - fist.p_world_wrist)
    tip_open_h = R.T @ (open_hand.landmarks["index_tip"] - open_hand.p_world_wrist)
    assert tip_h[1] < -0.02
    assert tip_h[2] < tip_open_h[2] - 0.05


@pytest.mark.parametrize("side,sign", [("right", 1.0), ("left", -1.0)])
def test_thumb_lies_on_the_radial_side(side, sign):
    hand = Hand(HandParams(side=side))
    R, w = hand.R_world_hand, hand.p_world_wrist
    thumb = R.T @ (hand.landmarks["thumb_tip"] - w)
    little = R.T @ (hand.landmarks["little_tip"] - w)
    assert sign * thumb[0] > 0.03 and sign * little[0] < 0
    # z_H points from the wrist to the middle MCP.
    mid = R.T @ (hand.landmarks["middle_mcp"] - w)
    np.testing.assert_allclose(mid[:2], 0.0, atol=1e-12)


def test_default_pose_fingers_up_palm_towards_robot():
    hand = Hand()
    lm = hand.landmarks
    assert (lm["middle_tip"] - lm["wrist"])[2] > 0.15
    palm_normal = -hand.R_world_hand[:, 1]  # volar = -y_H
    np.testing.assert_allclose(palm_normal, [-1.0, 0.0, 0.0], atol=1e-12)


def test_capsules_built_from_landmarks():
    hand = Hand(HandParams(spread_deg=12.0))
    caps = hand.finger_capsules()
    assert set(caps) == set(FINGERS)
    for f, c in caps.items():
        np.testing.assert_allclose(c.base, hand.landmarks[f"{f}_mcp"])
        np.testing.assert_allclose(c.tip, hand.landmarks[f"{f}_tip"])
        assert c.radius_m == hand.finger_radius_m(f)
    palm = hand.palm_capsule()
    np.testing.assert_allclose(palm.base, hand.landmarks["wrist"])
    np.testing.assert_allclose(palm.tip, hand.landmarks["middle_mcp"])
    # Perimeter-equivalent radius lies between the half thickness and the half breadth.
    assert hand.params.palm_thickness_m / 2 < palm.radius_m < hand.params.hand_breadth_m / 2
    # 4 fingers x 3 phalanges + thumb x 3 (metacarpal, proximal, distal).
    assert len(hand.phalanx_capsules()) == 15
    # A drawn distal phalanx ends one radius short of the fingertip landmark.
    distal = next(c for c in hand.phalanx_capsules() if c.name == "index_distal")
    gap = np.linalg.norm(np.asarray(distal.tip) - hand.landmarks["index_tip"])
    assert gap == pytest.approx(distal.radius_m, rel=1e-9)


def test_python_landmarks_equal_mujoco_sites_for_random_poses(rng):
    for _ in range(6):
        params = HandParams(
            side=str(rng.choice(["left", "right"])),  # type: ignore[arg-type]
            hand_length_m=float(rng.uniform(0.16, 0.21)),
            p_world_wrist=tuple(rng.uniform(-1, 1, 3)),  # type: ignore[arg-type]
            rpy_world_hand_rad=tuple(rng.uniform(-math.pi, math.pi, 3)),  # type: ignore[arg-type]
            spread_deg=float(rng.uniform(0, 20)),
            openness=float(rng.uniform(0, 1)),
            finger_flexion_deg=tuple(rng.uniform(-5, 20, 5)),  # type: ignore[arg-type]
        )
        hand = Hand(params, prefix="h_")
        model, data = compile_body(hand.mjcf())
        sites = mujoco_sites(model, data, "h_")
        assert set(sites) == set(hand.points)
        for name, p in hand.points.items():
            np.testing.assert_allclose(sites[name], p, atol=1e-9)
        assert model.njnt == 0  # a rigid mannequin hand


def test_two_hands_with_different_prefixes_compile_together():
    a = Hand(HandParams(side="left", p_world_wrist=(0.7, 0.3, 1.0)), prefix="lh_")
    b = Hand(HandParams(side="right"), prefix="rh_")
    model, _ = compile_body(a.mjcf() + "\n" + b.mjcf())
    assert model.nsite == 2 * len(a.points)


def test_bad_parameters_name_the_field():
    with pytest.raises(InputError, match="openness"):
        HandParams(openness=1.5)
    with pytest.raises(InputError, match="side"):
        HandParams(side="middle")  # type: ignore[arg-type]


def test_hand_skeleton_reports_only_its_own_side():
    sk = Hand(HandParams(side="right")).skeleton()
    assert len(sk) == 25
    assert sk.tracked["HandTipRight"] and not sk.tracked["HandTipLeft"]
    assert np.all(np.isnan(sk["ElbowRight"]))


def test_hand_from_pose_round_trip(rng):
    from dressbot.core.transforms import matrix_from_rpy

    for rpy in ((0.1, -0.4, 2.0), (0.0, math.pi / 2, 0.3), tuple(rng.uniform(-3, 3, 3))):
        R = matrix_from_rpy(rpy)
        hand = Hand(HandParams.from_pose((0.5, 0.1, 1.0), R, side="left"))
        np.testing.assert_allclose(hand.R_world_hand, R, atol=1e-9)
        np.testing.assert_allclose(hand.landmarks["wrist"], [0.5, 0.1, 1.0])
    with pytest.raises(InputError, match="rotation"):
        HandParams.from_pose((0, 0, 0), np.diag([1.0, 1.0, -1.0]))


def test_optional_stand_reaches_the_floor_and_keeps_landmarks():
    plain = Hand()
    mounted = Hand(HandParams(with_stand=True, rpy_world_hand_rad=(0.2, 0.1, -1.5)))
    model, data = compile_body(mounted.mjcf())
    import mujoco

    gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "hand_stand")
    assert gid >= 0
    # Vertical rod: its axis is the world z and its lower end is at the floor.
    axis = data.geom_xmat[gid].reshape(3, 3)[:, 2]
    assert abs(abs(axis[2]) - 1.0) < 1e-9
    low = data.geom_xpos[gid][2] - model.geom_size[gid, 1]
    assert low == pytest.approx(0.0, abs=1e-9)
    assert set(plain.landmarks) == set(mounted.landmarks)

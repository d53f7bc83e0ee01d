"""Training poses and Motions A-D: ranges, limitation, main angles, view filter, seeds."""

import math

import numpy as np
import pytest

from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.motions import hands_in_view, motion_angles, motion_poses, random_poses
from dressbot.tasks.jacket.topview import (
    topview_user,
)


def test_right_limitation_narrows_only_the_right_arm():
    base, lim = topview_user(), topview_user(right_limitation=1.0)
    names = base.joint_names
    assert np.all(lim.joint_ranges()[:, 1] <= base.joint_ranges()[:, 1])
    assert lim.joint_ranges()[names.index("right_shoulder_flexion"), 1] == pytest.approx(math.radians(70))
    left = [i for i, n in enumerate(names) if n.startswith("left_")]
    np.testing.assert_array_equal(lim.joint_ranges()[left], base.joint_ranges()[left])
    q = motion_poses("C", 200, lim, np.random.default_rng(1))
    assert np.all(lim.within_ranges(q))
    assert q[:, names.index("right_shoulder_flexion")].max() <= math.radians(70) + 1e-12
    assert q[:, names.index("left_shoulder_flexion")].max() > math.radians(85)


def test_motions_differ_in_their_main_angle_and_hand_path():
    rng = np.random.default_rng(0)
    std = {m: motion_angles(m, 400, rng).std(axis=0) for m in "ABCD"}
    assert np.argmax(std["A"]) == 1  # left-right: horizontal angle
    assert np.argmax(std["B"]) == 3  # forward-backward: elbow
    assert np.argmax(std["C"]) == 0  # up-down: elevation
    assert std["D"][0] > 0.2 and std["D"][1] > 0.2  # circles: both
    body = topview_user()
    hand = {m: body.part_centres(motion_poses(m, 400, body, rng))[:, PARTS.index("l_hand")].std(axis=0)
            for m in "ABCD"}
    assert np.argmax(hand["A"]) == 1 and np.argmax(hand["C"]) == 2  # sideways; up-down
    assert hand["B"][1] < 0.5 * min(hand["B"][0], hand["B"][2])  # forward-back (and up), not sideways


def test_random_poses_are_in_range_in_view_and_seeded(camera):
    body = topview_user(right_limitation=0.5)
    q = random_poses(body, 300, np.random.default_rng(4), camera)
    assert q.shape == (300, body.n_joints)
    assert np.all(body.within_ranges(q)) and not np.any(body.arm_in_trunk(q))
    assert np.all(hands_in_view(body, q, camera))
    np.testing.assert_array_equal(q[:5], random_poses(body, 5, np.random.default_rng(4), camera))
    # they spread over the joint ranges (uniform sampling, then the view filter)
    i = body.joint_names.index("left_elbow_flexion")
    assert q[:, i].min() < math.radians(20) and q[:, i].max() > math.radians(130)

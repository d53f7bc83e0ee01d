"""The simulated user's reach within their joint ranges, and their arms as the garment sees them."""

import numpy as np

from dressbot.garments.jacket import ARMHOLE_POINT_ON_UPPER_ARM
from dressbot.sim.interfaces import Pose
from dressbot.tasks.jacket.topview import topview_user
from dressbot.tasks.jacket.user import SimulatedUser, arm_chain, user_reach


def test_user_reach_respects_ranges_and_limitation():
    healthy, limited = topview_user(), topview_user(right_limitation=1.0)
    arm = np.radians([30, 30, 0, 30])
    q0 = healthy.q_from_arm_angles(arm, arm)
    assert limited.within_ranges(q0)
    high_q = healthy.q_from_arm_angles(arm, np.radians([120, 30, 0, 10]))
    high = healthy.part_centres(high_q)[0, 7]  # the right hand of an arm raised high in front
    ok = user_reach(healthy, q0, high, "right")
    lim = user_reach(limited, q0, high, "right")
    assert ok.residual_m < 0.02
    assert lim.residual_m > 0.1
    assert limited.within_ranges(lim.q)
    left = [i for i, n in enumerate(limited.joint_names) if n.startswith("left_")]
    np.testing.assert_array_equal(lim.q[left], q0[left])  # the other arm does not move
    # the left upper arm's armhole point (35 % from the shoulder) goes to a ring it can reach
    pts = healthy.points(healthy.q_from_arm_angles(np.radians([15, -20, 0, 30]), arm))
    ring = pts["left_shoulder"] + ARMHOLE_POINT_ON_UPPER_ARM * (pts["left_elbow"] - pts["left_shoulder"])
    back = user_reach(healthy, q0, ring, "left", with_part="upper_arm")
    assert back.residual_m < 0.01


def test_simulated_user_world_frame_and_pose_versions():
    body = topview_user()
    q0 = body.neutral_q()
    base = Pose(np.array([0.1, -0.2, 0.93]), np.eye(3))
    user = SimulatedUser(body, q0, base)
    chain = user.arm_chain("right")
    ref = arm_chain(body, q0, "right")
    for c, r in zip(chain, ref, strict=True):
        np.testing.assert_allclose(c.base_array, r.base_array + base.p, atol=1e-12)
        assert c.radius_m == r.radius_m
    v = {s: user.pose_version(s) for s in ("left", "right")}
    target = user.arm_chain("right")[0].tip_array + np.array([0.05, 0.0, 0.05])  # world frame
    res = user.reach(target, "right")
    assert user.pose_version("right") == v["right"] + 1 and user.pose_version("left") == v["left"]
    hand = user.arm_chain("right")[0]  # the cache follows the new pose
    assert abs(np.linalg.norm(0.5 * (hand.base_array + hand.tip_array) - target) - res.residual_m) < 1e-9

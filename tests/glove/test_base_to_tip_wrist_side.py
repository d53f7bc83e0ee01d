"""Base-to-tip's wrist grasp and dead reckoning (docs/glove.md, sixth session): the wrist gripper takes the
cuff on the side the opening must move to, so eq. (4)'s shared visual term moves it away from the hand;
a reckoned opening keeps the image's offset from the grasp line only while the hand finger it was seen on
holds it, and lies on the grasp line once it has come off in front of that finger's tip."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.tasks.glove import primitives as P
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_fig5
from dressbot.tasks.glove.world import GloveWorld

KIN = replace(GloveTaskConfig(), robot_backend="kinematic")


@pytest.fixture(scope="module")
def w():
    hand = make_hand()
    world = GloveWorld(hand, sample_fig5(hand, 1).model(hand), KIN, 1)
    yield world
    world.close()


def test_the_wrist_grasp_is_on_the_side_the_opening_moves_to(w):
    h = w.hand
    x = h.R[:, 0]
    ring_tip, index_tip = h.fingers[3].tip_array, h.fingers[1].tip_array
    # an opening on the middle finger going to the ring finger (-x): the -x edge ("right" key)
    c1 = h.fingers[2].point_at_depth(0.01)
    assert P.wrist_grasp_edge(w, 3, c1) == "right"
    assert P.wrist_grasp_edge(w, 1, c1) == "left"
    # the target's side, even where the opening lies beyond it (dev seed 7: the ring glove finger's opening
    # 11 mm beyond the ring tip on the -x side); the middle finger (on the axis): the side of the motion
    assert P.wrist_grasp_edge(w, 3, h.fingers[3].tip_array - 0.011 * h.R[:, 0]) == "right"
    assert P.wrist_grasp_edge(w, 0, c1) == "left"
    assert P.wrist_grasp_edge(w, 2, h.fingers[1].point_at_depth(0.01)) == "right"
    assert P.wrist_grasp_edge(w, 2, h.fingers[3].point_at_depth(0.01)) == "left"
    pts = w.wrist_grasp_points(h.root.point_at_depth(0.13))
    # the chosen edge lies on the side of the motion: eq. (4) moving both arms by (tip - c1) sideways
    # takes the wrist gripper farther from the hand's axis, not across it
    for tip, finger in ((ring_tip, 3), (index_tip, 1)):
        edge = pts[P.wrist_grasp_edge(w, finger, c1)]
        lateral = float((tip - c1) @ x)
        side = float((edge - h.root.base_array) @ x)
        assert np.sign(lateral) == np.sign(side)
        assert abs(side + lateral) > abs(side)


def test_an_opening_on_a_finger_is_held_by_it_until_it_is_in_front_of_its_tip(w):
    h = w.hand
    ring = h.fingers[3]
    on_ring = ring.point_at_depth(0.02)  # on the ring finger's axis, 20 mm from its tip
    assert P.holding_finger(w, on_ring) == 3  # e.g. the little glove finger's opening around the ring finger
    # beside the ring finger's axis by more than an opening around it can be (13 mm, dev seed 7's ring
    # glove finger): not held; nor over the palm, between the middle and ring bases
    beside = on_ring + 0.013 * h.R[:, 0]
    assert P.holding_finger(w, beside) is None
    between = 0.5 * (h.fingers[2].base_array + h.fingers[3].base_array) - 0.03 * h.R[:, 2]
    assert P.holding_finger(w, between) is None
    assert not P.in_front_of_tip(w, 3, on_ring)
    assert P.in_front_of_tip(w, 3, ring.tip_array - 0.005 * ring.axis)


def test_the_held_wrist_opening_trails_the_grasps_by_the_sensed_stretch(w):
    """Both grasps pull the cuff towards the wrist with 3 N each (sensed): the opening they hold trails their
    midpoint by 6 N / 600 N/m = 10 mm towards the fingertips; no pull, no lag."""
    axis = w.hand.root.axis
    for a in ("left", "right"):
        w.arms[a].close_gripper()
    w.mode = "pull"
    try:
        for a in ("left", "right"):
            w._forces[a].clear()
            w._forces[a].extend([3.0 * axis] * 10)
        k = w.cfg.nominal_glove_stiffness_n_per_m
        assert w.held_opening_lag_m() == pytest.approx(6.0 / k)
        mid = 0.5 * (w.tip("left") + w.tip("right"))
        held = w.held_opening()
        assert held is not None
        assert float((mid - held) @ axis) == pytest.approx(0.010, abs=1e-9)
        for a in ("left", "right"):
            w._forces[a].clear()
            w._forces[a].extend([-1.0 * axis] * 10)  # pushed back: the fabric is slack, no lag
        assert w.held_opening_lag_m() == 0.0
    finally:
        w.mode = "free"
        for a in ("left", "right"):
            w._forces[a].clear()
            w.arms[a].open_gripper()


def test_a_side_approach_keeps_clear_of_the_hand_or_is_not_tried(w):
    h = w.hand
    y = h.R[:, 1]
    thumb = h.fingers[0]
    # the glove thumb hanging 30 mm under the thumb's tip: a clear way in exists, near the thumb's direction
    tip = thumb.tip_array - 0.03 * y
    side = P.fingertip_approach(w, thumb.base_array - 0.03 * y, tip)
    found = P.clear_side_approach(w, P.fingertip_grasp_point(w, tip), side)
    assert found is not None
    q, u = found
    assert float(u @ side) >= np.cos(np.radians(90.0)) - 1e-9
    way = q[None, :] + np.arange(0.0, 0.06 + 1e-9, 0.005)[:, None] * u[None, :]
    assert P._hand_distance_m(w, way) >= P.HAND_CLEARANCE_M - 1e-9
    # dev seed 14's stale glove thumb tip, 16 mm under the middle finger near its tip: every way in meets
    # the middle finger or its neighbours, so none is tried
    stale = h.fingers[2].point_at_depth(0.015) - 0.016 * y
    side = P.fingertip_approach(w, thumb.base_array - 0.03 * y, stale)
    assert side is not None
    assert P.clear_side_approach(w, P.fingertip_grasp_point(w, stale), side) is None


def test_open_jaws_beside_the_hand_are_seen_to_meet_it(w):
    """The wrist grasp points leave room for the open jaws; a wrist gripper that eq. (4) has moved to 7 mm
    beside the palm at the little finger's base (dev seed 14) would open its jaws into the little finger."""
    h = w.hand
    c = h.root.point_at_depth(0.14)
    for p in w.wrist_grasp_points(c).values():
        assert not w._jaws_meet_hand(p)
    neg, _ = h.section_extents_m(0.14)
    close = c - (neg + 0.007) * h.R[:, 0]
    assert w._jaws_meet_hand(close)
    assert not w._jaws_meet_hand(close + 0.03 * h.R[:, 1])  # 30 mm above the plane: over the fingers

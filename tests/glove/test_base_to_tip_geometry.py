"""Base-to-tip ends on what the camera sees, and the grippers' ways in and out clear the hand
(docs/glove.md, fifth session): a reckoned opening is never an entry without a frame showing it; a
glove fingertip below the hand is approached from the side it points to and clear of the hand's
capsules; a closed gripper over the hand is lifted before its jaws open."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.tasks.glove import primitives as P
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_fig5
from dressbot.tasks.glove.world import APPROACH_HEIGHT_M, OPEN_ABOVE_M, GloveWorld

KIN = replace(GloveTaskConfig(), robot_backend="kinematic")


def _world(seed: int = 1, cfg: GloveTaskConfig = KIN) -> GloveWorld:
    hand = make_hand()
    return GloveWorld(hand, sample_fig5(hand, seed).model(hand), cfg, seed)


def test_without_a_frame_of_the_opening_base_to_tip_never_reports_an_entry(monkeypatch):
    """The camera never shows the opening: eq. (4) runs on the reckoned estimate, which reaches the tip by
    construction (the old end test declared "over" on it); now the right arm parks, the frame still shows
    nothing, and the primitive reports no entry."""
    w = _world()
    try:
        obs, sk = w.observe()
        monkeypatch.setattr(w.perception, "opening_feature", lambda finger: None)
        plan = P.plan_base_to_tip(w, 2, sk["c_4_1"], w.perception.opening_on(obs, 3))
        out = P.base_to_tip(w, 2, sk["c_1_1"], sk["c_4_1"], sk["c_4_2"], plan)
    finally:
        w.close()
    assert not out.ok
    assert out.reason in ("timeout", "opening not seen over its fingertip (right arm moved out of view)",
                          "a gripper lost the glove")
    assert w.perception.fallbacks["feature_from_grasps"] > 0


def test_a_glove_fingertip_below_the_hand_is_approached_from_the_side_clear_of_the_hand():
    w = _world()
    try:
        hand = w.hand
        thumb = hand.fingers[0]
        y = hand.R[:, 1]
        # in the plane (on a finger): from above
        assert P.fingertip_approach(w, hand.fingers[2].base_array, hand.fingers[2].tip_array) is None
        # the glove thumb hanging 30 mm under the thumb's tip (Table I draws: 20-40 mm), along the thumb
        tip = thumb.tip_array - 0.03 * y
        side = P.fingertip_approach(w, thumb.base_array - 0.03 * y, tip)
        assert side is not None and abs(float(side @ y)) < 1e-9 and np.linalg.norm(side) == pytest.approx(1.0)
        assert float(side @ -thumb.axis) > 0.9 * np.linalg.norm(-thumb.axis - float(-thumb.axis @ y) * y)
        straight = P.fingertip_grasp_point(w, tip)
        caps = (hand.root, *hand.fingers)
        assert min(float(c.surface_distance_m(straight[None, :])[0]) for c in caps) < P.HAND_CLEARANCE_M
        grasp = P.clear_of_hand(w, straight, side)
        assert min(float(c.surface_distance_m(grasp[None, :])[0]) for c in caps) >= P.HAND_CLEARANCE_M - 1e-9
    finally:
        w.close()


def test_a_closed_gripper_over_the_hand_is_lifted_before_it_opens(monkeypatch):
    w = _world()
    try:
        hand = w.hand
        over_palm = hand.root.point_at_depth(0.09) + 0.008 * hand.R[:, 1]
        beside = w.wrist_grasp_points(hand.root.point_at_depth(0.09))["right"]
        assert w._over_hand(over_palm) and not w._over_hand(beside)
        w.move_free({"left": over_palm, "right": beside})
        for a in ("left", "right"):
            w.arms[a].close_gripper()
        w.hold(0.3)
        heights: dict[str, float] = {}
        for a in ("left", "right"):
            arm = w.arms[a]
            original = arm.open_gripper

            def opened(a=a, original=original) -> None:
                heights.setdefault(a, float((w.tip(a) - hand.root.base_array) @ hand.R[:, 1]))
                original()

            monkeypatch.setattr(arm, "open_gripper", opened)
        w.release()
    finally:
        w.close()
    assert heights["left"] > OPEN_ABOVE_M and heights["left"] == pytest.approx(APPROACH_HEIGHT_M, abs=0.01)
    assert heights["right"] < OPEN_ABOVE_M  # beside the hand it opens where it is

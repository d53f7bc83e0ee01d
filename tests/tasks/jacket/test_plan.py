"""Table I plan: goals per step, eq. (4) placement modes, the minimum arm distance schedule."""

import numpy as np
import pytest

from dressbot.core.errors import InputError, PerceptionError
from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.plan import PlanConfig, plan_table1
from dressbot.tasks.jacket.topview import topview_user

_BODY = topview_user()
JOINTS = _BODY.part_centres(_BODY.q_from_arm_angles(np.radians([55, 40, 0, 25]), np.radians([55, 40, 0, 25])))[0]
W = np.array([0.6, 0.3, 0.1])
MU = JOINTS[PARTS.index("r_hand")] + np.array([[0.05, 0.0, 0.0], [0.0, -0.2, 0.0], [0.02, 0.0, 0.0]])


def test_six_steps_follow_table1():
    cfg = PlanConfig(follow_reach=False)  # Table I on the start estimates (seed 003's own rule)
    p = plan_table1(JOINTS, W, MU, "personalised", cfg)
    assert [s.step for s in p.steps] == [1, 2, 3, 4, 5, 6]
    assert p.steps[5].right is None  # step 6: right gripper does not move
    drop = np.array([0, 0, cfg.armhole_drop_m])
    np.testing.assert_allclose(p.steps[1].right, p.armhole_target + drop)
    np.testing.assert_allclose(p.steps[2].right, JOINTS[PARTS.index("r_forearm")] + drop)
    np.testing.assert_allclose(p.steps[3].right, JOINTS[PARTS.index("r_upper_arm")] + drop)
    np.testing.assert_allclose(p.steps[1].left, p.steps[0].right)  # left gripper to the right shoulder area
    np.testing.assert_allclose(p.steps[5].left, p.steps[0].left)
    # the left gripper moves monotonically towards the left shoulder area in steps 3-5
    y = [s.left[1] for s in p.steps[1:]]
    assert all(a < b for a, b in zip(y, y[1:], strict=False))


def test_steps_3_4_follow_the_hands_step_2_move():
    """follow_reach (fifth session): forearm and upper-arm goals move with the hand's step-2 move, each in
    proportion to its distance from the shoulder (a straight arm swinging about it); naive: no move."""
    from dressbot.tasks.jacket.plan import follow_hand_move

    assert not PlanConfig().follow_reach  # tried on dev studies 0-5 and not adopted (docs/jacket.md)
    cfg = PlanConfig(follow_reach=True)
    drop = np.array([0, 0, cfg.armhole_drop_m])
    naive = plan_table1(JOINTS, W, MU, "naive", cfg)
    for k, part in ((2, "r_forearm"), (3, "r_upper_arm")):
        np.testing.assert_allclose(naive.steps[k].right, JOINTS[PARTS.index(part)] + drop)
    pers = plan_table1(JOINTS, W, MU, "personalised", cfg)
    move = pers.armhole_target - pers.p_hand
    assert np.linalg.norm(move) > 0.01
    shifts = [pers.steps[k].right - drop - JOINTS[PARTS.index(part)]
              for k, part in ((2, "r_forearm"), (3, "r_upper_arm"))]
    w = [float(np.linalg.norm(d) / np.linalg.norm(move)) for d in shifts]
    for d in shifts:  # along the hand's move
        np.testing.assert_allclose(np.cross(d, move), 0.0, atol=1e-12)
    assert 0.0 < w[1] < w[0] < 1.0  # the upper arm (nearer the shoulder) moves less than the forearm
    # the rule by hand: a point halfway from the pivot to the hand moves half the hand's move
    c, h = np.zeros(3), np.array([0.4, 0.0, 0.0])
    np.testing.assert_allclose(follow_hand_move([0.2, 0.0, 0.0], c, h, h + [0.0, 0.1, 0.0]), [0.2, 0.05, 0.0])
    np.testing.assert_allclose(follow_hand_move([0.2, 0.0, 0.0], c, h, h), [0.2, 0.0, 0.0])


def test_modes_choose_regions():
    pers = plan_table1(JOINTS, W, MU, "personalised")
    rehab = plan_table1(JOINTS, W, MU, "rehabilitation")
    naive = plan_table1(JOINTS, W, MU, "naive")
    assert pers.choice.region.value == "without_difficulty"
    assert rehab.choice.region.value == "with_difficulty"
    assert rehab.choice.component == 2
    np.testing.assert_allclose(naive.armhole_target, JOINTS[PARTS.index("r_hand")])
    assert naive.choice is None


def test_unseen_hand_and_bad_mode_rejected():
    J = JOINTS.copy()
    J[PARTS.index("r_hand")] = np.nan
    with pytest.raises(PerceptionError, match="r hand"):
        plan_table1(J, W, MU)
    with pytest.raises(InputError, match="mode"):
        plan_table1(JOINTS, W, MU, "fast")


def test_docs_state_the_plan_values_that_run():
    """docs/jacket.md ("Plan details") and PlanConfig agree (issue 16: the page once stated other values)."""
    import pathlib

    from dressbot.tasks.jacket.plan import PlanConfig

    text = (pathlib.Path(__file__).resolve().parents[3] / "docs" / "jacket.md").read_text(encoding="utf-8")
    cfg = PlanConfig()
    x, y, z = cfg.shoulder_area_offset_m
    assert f"(0, +-{y:.2f} outwards, +{z:.2f}) m" in text and x == 0.0
    assert " / ".join(f"{100 * f:.0f}" for f in cfg.towards_fractions) + " % of the way in steps 3 / 4 / 5" in text
    assert f"armhole hangs {cfg.armhole_drop_m:.2f} m below the gripper" in text

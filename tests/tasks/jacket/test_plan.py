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
    cfg = PlanConfig(refold_beyond_m=None)  # Table I on the start estimates (seed 003's own rule)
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


def test_hanging_elbow_is_the_lowest_point_the_segments_allow():
    from dressbot.tasks.jacket.plan import hanging_elbow

    S, H = np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.0, 0.0])
    E = hanging_elbow(S, H, 0.25, 0.2)
    assert np.linalg.norm(E - S) == pytest.approx(0.25) and np.linalg.norm(E - H) == pytest.approx(0.2)
    # by hand: the circle's centre at a = (0.25^2 - 0.2^2 + 0.3^2) / 0.6 = 0.1875 along S -> H, radius
    # sqrt(0.25^2 - a^2) = 0.1654, straight down from it
    np.testing.assert_allclose(E, [0.1875, 0.0, -np.sqrt(0.25**2 - 0.1875**2)], atol=1e-12)
    np.testing.assert_allclose(hanging_elbow(S, [1.0, 0.0, 0.0], 0.25, 0.2), [0.25, 0.0, 0.0])  # out of reach
    # the traced trial (dev study 0, level 0.5, personalised): 3 cm from the simulated user's elbow
    E = hanging_elbow([0.479, -0.182, 0.113], [0.862, -0.256, -0.099], 0.186 * 1.755, 0.2 * 1.755)
    assert np.linalg.norm(E - [0.539, -0.209, -0.204]) < 0.04


def test_refolded_plan_in_both_modes():
    """refold_beyond_m = 0 (sixth session): steps 3-5 on the hanging-elbow arm in every mode (the naive
    goal is the hand estimate, which can be 0.25-0.35 m off the hand); None keeps Table I's start
    estimates (test_six_steps_follow_table1)."""
    from dressbot.tasks.jacket.plan import hanging_elbow

    cfg = PlanConfig()
    assert cfg.refold_beyond_m == pytest.approx(0.0)
    drop = np.array([0, 0, cfg.armhole_drop_m])
    joint = JOINTS[PARTS.index("r_shoulder")] + [0.0, -cfg.shoulder_area_offset_m[1], 0.0]
    mu = JOINTS[PARTS.index("r_hand")] + np.array([[0.0, 0.2, 0.0]] * 3)  # every component 0.2 m inwards
    for plan in (plan_table1(JOINTS, W, mu, "personalised", cfg), plan_table1(JOINTS, W, MU, "naive", cfg)):
        E = hanging_elbow(joint, plan.armhole_target, cfg.upper_arm_m, cfg.forearm_to_hand_centre_m)
        ring3, ring4, ring5 = (plan.steps[k].right - drop for k in (2, 3, 4))
        side = ring4 - 0.5 * (E + joint)
        np.testing.assert_allclose(ring3, E + cfg.elbow_rise_fraction * (joint - E) + side)
        np.testing.assert_allclose(
            ring5 - side - joint, cfg.shoulder_overshoot_m * (joint - E) / np.linalg.norm(joint - E)
        )
        assert side[2] == pytest.approx(0.0)
        back = (E - plan.armhole_target)[:2]
        back /= np.linalg.norm(back)
        outward = np.array([-back[1], back[0]])  # square to the forearm's line ...
        if outward @ (JOINTS[PARTS.index("r_shoulder")] - JOINTS[PARTS.index("l_shoulder")])[:2] < 0:
            outward = -outward  # ... away from the torso (the right shoulder is on the user's right)
        assert side[:2] @ back == pytest.approx(cfg.beside_upper_arm_m)  # past the elbow, on the forearm's line
        assert side[:2] @ outward == pytest.approx(cfg.outward_of_upper_arm_m)


def test_refolded_gripper_clears_the_hanging_upper_arm():
    """The gripper box above each refolded armhole goal keeps clear of the upper arm the plan assumes
    (segment hanging elbow -> shoulder joint, radius 0.05 m): the fifth session's goals (no outward offset)
    put it 4 cm into that arm in step 3."""
    from dressbot.tasks.jacket.arm_motion import GRIPPER_BOX_RADIUS_M
    from dressbot.tasks.jacket.plan import hanging_elbow

    def gap(cfg: PlanConfig) -> float:
        plan = plan_table1(JOINTS, W, MU, "naive", cfg)
        joint = JOINTS[PARTS.index("r_shoulder")] + [0.0, -cfg.shoulder_area_offset_m[1], 0.0]
        E = hanging_elbow(joint, plan.armhole_target, cfg.upper_arm_m, cfg.forearm_to_hand_centre_m)
        d = []
        for k in (2, 3):  # steps 3 and 4 (step 5 is at the shoulder, above the arm)
            g = plan.steps[k].right
            t = np.clip((g - E) @ (joint - E) / ((joint - E) @ (joint - E)), 0.0, 1.0)
            d.append(np.linalg.norm(g - (E + t * (joint - E))) - 0.05 - GRIPPER_BOX_RADIUS_M)
        return min(d)

    assert gap(PlanConfig()) > 0.02
    assert gap(PlanConfig(outward_of_upper_arm_m=0.0, elbow_rise_fraction=0.0)) < 0.0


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

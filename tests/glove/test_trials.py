"""Whole-trial properties: baseline 1's 15 N stop, misplaced fingers resolved within k actions, determinism."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.experiments.runner import TrialSpec
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.decision import Primitive, select_action
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_misplaced, sample_table1
from dressbot.tasks.glove.trial import run_trial, trial_fn
from dressbot.tasks.glove.world import GloveWorld

#: the kinematic robot with ground-truth perception (the decision and mechanics without arm dynamics)
GT = replace(GloveTaskConfig(), perception="ground_truth", robot_backend="kinematic")


def _jammed_seed() -> int:
    hand = make_hand()
    for seed in range(50):
        st = sample_table1(hand, seed).state
        if any(st.host_of(j) is None for j in range(1, 5)):
            return seed
    raise AssertionError("no initial state with a free hand finger in 50 seeds")


def test_baseline1_stops_at_the_safety_force():
    seed = _jammed_seed()
    result, world = run_trial("baseline_1", sample_table1(make_hand(), seed), seed, GT)
    limit = GT.robot.safety_force_n
    if result.metrics["terminated"] == "safety":
        # the monitor acts on the sensed estimate, which reads the arm's unmodelled joint friction (0.2 N m
        # per joint while moving) and joint-torque noise (0.1 N m) as up to ~2.5 N at the grasp point: the
        # true force at the stop is within that of the limit, and the stop comes in the control step that
        # crosses it (no more than ~1 N of rise per step at the pulling speed)
        assert limit - 2.5 < max(result.peak_force_n.values()) < limit + 1.0
        assert not result.success
    else:
        assert max(result.peak_force_n.values()) <= limit


@pytest.mark.parametrize("n", [1, 2, 3])
def test_misplaced_fingers_resolved_with_at_most_n_ideal_base_to_tip_actions(n):
    """Decision process + mechanics with an ideal base-to-tip executor (ground-truth perception)."""
    hand = make_hand()
    for seed in range(3):
        model = sample_misplaced(hand, seed, n).model(hand)
        # k: glove fingers not around their target (n misplaced, plus the free one when n = 1)
        k = sum(1 for i in range(5) if model.state.contains[i] != (i,))
        world = GloveWorld(hand, model, GT, seed)
        actions = 0
        for _ in range(12):
            obs, _ = world.observe()
            obs = replace(obs, ee_force_n=10.0)  # root caught: the decision moves on to the fingers
            sel = select_action(obs, GT.conditions, lambda a, c: float(c.index))
            if sel is None or sel.primitive is not Primitive.BASE_TO_TIP:
                break
            i = sel.component.index - 1
            model.state.contains[i] = ()
            model.place_finger(i, i, push_dir=hand.fingers[i].tip_array - model.opening_centre(i))
            actions += 1
        assert all(model.state.contains[i] == (i,) for i in range(5))
        assert actions <= k


@pytest.mark.slow
def test_a_whole_trial_is_deterministic_by_seed():
    # seed 6, its first four primitives: pulling, angle alignment, pulling, base-to-tip, i.e. every primitive
    # (seed 5, used before, no longer reaches a base-to-tip in its first eight since the sixth session's
    # wrist-side grasp); the whole trial repeats these primitives up to its budget, many times the CPU for no
    # other code path
    spec = TrialSpec("glove.table1", "ours", 6, {"scenario": "table1", "config": {"max_primitives": 4}})
    a, b = trial_fn(spec), trial_fn(spec)
    assert {s["primitive"] for s in a.metrics["sequence"]} == {"pulling", "angle_alignment", "base_to_tip"}
    assert a.success == b.success and a.time_s == b.time_s
    assert a.metrics["sequence"] == b.metrics["sequence"]
    assert np.isclose(a.peak_force_n["left"], b.peak_force_n["left"])


@pytest.mark.slow
def test_report_section_tiny(tmp_path):
    from dressbot.experiments.report_types import ReportSection
    from dressbot.tasks.glove.report import build_section

    sec = build_section("tiny", tmp_path, progress=False)
    assert isinstance(sec, ReportSection) and sec.key == "glove"
    # the report's section runs the development seeds only (no "held_out"); Table I's fallback and oracle
    # counts are summed beside the experiments
    assert set(sec.summary) == {"table1", "fig4", "fig5", "perception_fallbacks", "oracle_reads"}
    assert sec.summary["oracle_reads"] == {}  # image perception reads no truth
    for m in ("baseline_1", "baseline_2", "ours"):
        s = sec.summary["table1"][m]
        assert s["trials"] == 1 and s["successes"] in (0, 1)
    # the smoke profile's Fig. 4 runs the ends of the range only (one trial each)
    assert {n: v["trials"] for n, v in sec.summary["fig4"].items()} == {"1": 1, "4": 1}
    assert all(p.exists() for p, _ in sec.figures)
    assert (tmp_path / "comparison.md").exists() and (tmp_path / "summary.json").exists()


def test_a_safety_stop_keeps_the_primitive_sequence_up_to_it():
    """With a 3 N limit, ours is stopped during its first pulling (the caught test needs > 5 N): the
    record still says which primitive was running and that a safety stop ended it."""
    seed = _jammed_seed()
    cfg = replace(GT, robot=replace(GT.robot, safety_force_n=3.0))
    result, _ = run_trial("ours", sample_table1(make_hand(), seed), seed, cfg)
    seq = result.metrics["sequence"]
    assert result.metrics["terminated"] == "safety" and not result.success
    assert seq and seq[-1]["primitive"] == "pulling" and seq[-1]["ok"] is False
    assert seq[-1]["outcome"].startswith("safety stop")


def test_release_opens_the_grippers_and_sends_them_out_of_the_cameras_view(monkeypatch):
    hand = make_hand()
    world = GloveWorld(hand, sample_table1(hand, 0).model(hand), GT, 0)
    assert world.grasp(world.wrist_grasp_points(world.oracle.for_evaluation.wrist_opening()))
    assert all(world.closed(a) for a in ("left", "right"))
    held = {a: world.tip(a) for a in ("left", "right")}
    moves: list[dict[str, np.ndarray]] = []
    move_free = world.move_free

    def spy(targets, timeout_s=8.0):
        moves.append({a: np.array(p) for a, p in targets.items()})
        move_free(targets, timeout_s)

    monkeypatch.setattr(world, "move_free", spy)
    world.release()
    assert len(moves) == 1  # straight to the park poses (see GloveWorld.release on the lift taken out)
    for arm in ("left", "right"):
        np.testing.assert_array_equal(moves[0][arm], world.park[arm])
        assert np.linalg.norm(world.tip(arm) - world.park[arm]) < 0.006
        assert np.linalg.norm(world.tip(arm) - held[arm]) > 0.05  # it left the grasp
        assert not world.closed(arm)


def test_wrist_grasp_points_are_set_sideways_from_the_hand_not_from_the_perceived_centre():
    """A perceived wrist centre 10 mm off sideways put one open jaw 6 mm into the index finger (MuJoCo
    dev seeds 2 and 5, 16-21 N); the points keep the centre's depth and height only."""
    hand = make_hand()
    world = GloveWorld(hand, sample_table1(hand, 0).model(hand), GT, 0)
    c11 = world.oracle.for_evaluation.wrist_opening()
    x, y = hand.R[:, 0], hand.R[:, 1]
    ref = world.wrist_grasp_points(c11)
    off = world.wrist_grasp_points(c11 - 0.01 * x + 0.004 * y)
    for arm in ("left", "right"):
        np.testing.assert_allclose(off[arm] - ref[arm], 0.004 * y, atol=1e-9)
    # beside the hand on both sides, symmetric about its axis up to the hand's own asymmetry
    lateral = {a: float((ref[a] - hand.root.base_array) @ x) for a in ("left", "right")}
    assert lateral["left"] > 0.03 and lateral["right"] < -0.03


def test_fig4_counts_only_trials_without_detection_or_controller_failures():
    from dressbot.tasks.glove.experiments import summarise

    def rec(seed, success, b2t):
        seq = [{"primitive": "base_to_tip", "component": "index", "ok": ok, "needed": needed} for ok, needed in b2t]
        return {"experiment": "glove.fig4", "method": "ours", "seed": seed, "params": {"n": 2}, "success": success,
                "peak_force_n": {}, "metrics": {"sequence": seq, "counts": {"base_to_tip": len(seq)},
                                                "initial": {"not_around": 2}, "terminated": "no valid action"}}

    records = [rec(0, True, [(True, True), (True, True)]),  # valid: 2 actions
               rec(1, True, [(False, True), (True, True)]),  # a base-to-tip timed out: controller failure
               rec(2, True, [(True, False)]),  # selected for a finger already on: detection failure
               rec(3, False, [(True, True)])]  # the trial failed
    fig4 = summarise(records)["fig4"]["2"]
    assert fig4["trials"] == 4 and fig4["valid_trials"] == 1 and fig4["base_to_tip_counts"] == [2]


def test_a_pull_stopped_as_caught_is_caught_to_the_decision_after_it():
    """Seed 000 decides on the state a pull was caught in (§III-B: "caught while pulling due to
    friction"): the decision after a caught pull reads the same caught test on the same samples. Before,
    it re-read the estimate after the arms had stopped (0.3 N under the held glove's tension, the
    deadband; the moving arms had read 0.8-1.0 N over it, joint friction) and the pull took the larger
    arm's sample per step before averaging; the decision saw "not caught" and pulled again (dev seeds 0
    and 1: 19 of 20 pulls)."""
    from dressbot.tasks.glove.primitives import pulling

    hand = make_hand()
    world = GloveWorld(hand, sample_table1(hand, 0).model(hand), GT, 0)
    obs, sk = world.observe()
    assert obs.ee_force_n < GT.conditions.caught_force_n  # nothing held yet
    out = pulling(world, sk["c_1_1"])
    assert out.reason.startswith("caught")
    obs, _ = world.observe()
    assert obs.ee_force_n > GT.conditions.caught_force_n
    assert world.held_opening() is not None  # still holding: angle alignment may use the grasp


def test_a_glove_thumb_below_the_hands_plane_is_grasped_where_it_is_perceived():
    """The glove thumb's tip lies 65-84 mm palmar of the hand's plane (the thumb points down from the
    palm); a grasp 15 mm above the plane is out of the coupling's reach (dev seeds 2 and 5: every thumb
    base-to-tip closed on nothing). Perceived below the plane, the tip is grasped 15 mm above itself."""
    from dressbot.garments.glove_coupling import FINGERTIP
    from dressbot.tasks.glove.primitives import FINGERTIP_GRASP_HEIGHT_M, fingertip_grasp_point

    hand = make_hand()
    world = GloveWorld(hand, sample_table1(hand, 5).model(hand), GT, 5)
    model = world.oracle.for_evaluation
    coupling = world.oracle._coupling
    y, base = hand.R[:, 1], hand.root.base_array
    thumb_tip = model.finger_tip(0)
    assert float((thumb_tip - base) @ y) < -0.06  # seed 5: the free glove thumb hangs 84 mm below
    p = fingertip_grasp_point(world, thumb_tip)
    np.testing.assert_allclose(p, thumb_tip + FINGERTIP_GRASP_HEIGHT_M * y, atol=1e-12)
    g = coupling._classify(p)
    assert g is not None and (g.feature, g.finger) == (FINGERTIP, 0)
    old = world.above_hand(thumb_tip, FINGERTIP_GRASP_HEIGHT_M)  # the rule before: from the hand's plane
    g_old = coupling._classify(old)
    assert g_old is None or (g_old.feature, g_old.finger) != (FINGERTIP, 0)
    # a glove fingertip lying on a finger in the plane is still taken from the plane's height
    index_tip = model.finger_tip(1)
    np.testing.assert_allclose(fingertip_grasp_point(world, index_tip),
                               world.above_hand(index_tip, FINGERTIP_GRASP_HEIGHT_M), atol=1e-12)
    world.close()

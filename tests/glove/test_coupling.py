"""The glove as the world steps it (``garments.glove_coupling``): grasps by closing grippers, the pulling,
angle and finger settings from what the grippers hold, the state transitions triggered by gripper
motion, and no garment writes from task code."""

from __future__ import annotations

import sys
from typing import NamedTuple

import numpy as np
import pytest

from dressbot.core.rng import substream
from dressbot.experiments.runner import TrialSpec
from dressbot.garments.glove import FingerManipulation, GloveModel
from dressbot.garments.glove_coupling import GloveCoupling
from dressbot.sim import GraspStatus, KinematicRobot
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_fig5, sample_table1
from dressbot.tasks.glove.trial import trial_fn

HAND = make_hand()


class G(NamedTuple):
    p_world_m: np.ndarray
    closed: bool


def _coupling(seed: int = 0, scen=sample_table1) -> GloveCoupling:
    return GloveCoupling(scen(HAND, seed).model(HAND), substream(seed, "test.fabric"), 0.012)


def _rim(c: GloveCoupling) -> tuple[np.ndarray, np.ndarray]:
    neg, pos = c.model.rim_edges()  # the wrist opening's two lateral edges (-x, +x)
    return pos, neg


def test_a_closing_gripper_holds_the_nearest_glove_feature_in_reach():
    c = _coupling()
    m = c.model
    a, b = _rim(c)
    places = {"a": a, "b": m.palm_tip(), "c": m.finger_tip(2), "d": m.palm_tip() + np.array([0.0, 0.0, 0.2])}
    c.advance(0.0, 0.0, {k: G(p, False) for k, p in places.items()})
    c.advance(0.02, 0.02, {k: G(p, True) for k, p in places.items()})
    held = {k: c.grasp_of(k) for k in "abc"}
    assert [None if g is None else (g.feature, g.finger) for g in held.values()] == [
        ("cuff", -1), ("palm_end", -1), ("fingertip", 2)]
    assert c.grasp_of("d") is None and not c.holds("d")
    c.advance(0.04, 0.02, {k: G(p, k != "a") for k, p in places.items()})
    assert not c.holds("a")  # opening lets go


def test_a_gripper_at_a_glove_fingertip_holds_that_finger_where_another_overlaps_it():
    """Fig. 5's seed 9: the middle glove finger lies on the ring finger and the free ring glove finger's
    fabric passes within 0.1 mm of its tip; a gripper closed 2 mm from the middle tip holds the middle."""
    c = _coupling(9, sample_fig5)
    m = c.model
    assert m.state.contains[2] == (3,) and m.state.contains[3] == ()
    p = m.finger_tip(2) + 0.002 * HAND.R[:, 1]
    c.advance(0.0, 0.0, {"g": G(p, False)})
    c.advance(0.02, 0.02, {"g": G(p, True)})
    held = c.grasp_of("g")
    assert held is not None and (held.feature, held.finger) == ("fingertip", 2)


def test_a_gripper_closing_on_nothing_reports_a_closed_empty_grasp():
    robot = KinematicRobot("baxter", base_pos=(0.0, 0.0, 0.93))
    robot.sim.add_garment(_coupling())
    arm = robot.arm("left")
    arm.close_gripper()
    robot.step()
    assert arm.grasp_status() is GraspStatus.CLOSED_EMPTY


def test_two_grippers_on_the_cuff_pull_the_opening_and_the_glove_resists():
    c = _coupling(3)
    a, b = _rim(c)
    axis = HAND.root.axis
    c.advance(0.0, 0.0, {"l": G(a, True), "r": G(b, True)})
    assert c.mode == "pull"
    d0 = c.model.state.root_depth_m
    for k in range(1, 60):
        f = c.advance(0.02 * k, 0.02, {"l": G(a + 0.0005 * k * axis, True), "r": G(b + 0.0005 * k * axis, True)})
        assert float((f["l"] + f["r"]) @ axis) <= 1e-9  # the glove pulls the grippers back
    assert c.model.state.root_depth_m > d0


def test_the_fabric_resettles_once_after_the_held_opening_is_moved_back_and_stops():
    c = _coupling(1)
    a, b = _rim(c)
    axis = HAND.root.axis
    free = [i for i, h in enumerate(c.model.state.contains) if not h]
    before = c.model.state.free_offset_m.copy()
    t, k = 0.0, 0

    def at(s_m: float) -> dict[str, G]:
        return {"l": G(a + s_m * axis, True), "r": G(b + s_m * axis, True)}

    path = [0.0005 * j for j in range(20)]  # 1 cm forward
    path += [path[-1] - 0.001 * j for j in range(1, 11)]  # 1 cm back: not enough to resettle
    path += [path[-1]] * 5
    for s in path:
        t += 0.02
        k += 1
        c.advance(t, 0.02, at(s))
    assert c.relaxations == 0
    path = [path[-1] - 0.001 * j for j in range(1, 31)] + [path[-1] - 0.03] * 5  # 3 cm back, then still
    for s in path:
        t += 0.02
        c.advance(t, 0.02, at(s))
    assert c.relaxations == 1
    if free:
        assert not np.allclose(c.model.state.free_offset_m[free], before[free])


def test_the_palm_end_grasp_drags_the_compliant_fold_and_stretches_the_palm():
    c = _coupling(2)
    a, _ = _rim(c)
    m = c.model
    p = m.palm_tip()
    c.advance(0.0, 0.0, {"l": G(a, True), "r": G(p, True)})
    assert c.mode == "angle"
    axis, wrist = HAND.root.axis, HAND.root.base_array
    assert float(np.linalg.norm(m.state.fold_m)) > 0.005
    lateral = np.zeros(3)  # the gripper goes to the hand's axis (eq. (2)'s x, y -> 0)
    # on the axis, and 1 cm beyond the palm's rest length towards the fingertips: the palm is stretched
    q = m.root_point(m.state.root_depth_m - float(m.palm_length_m[2]) - 0.01) + lateral
    fold0 = m.state.fold_m.copy()
    f = c.advance(0.02, 0.02, {"l": G(a, True), "r": G(q, True)})
    x_g = (q - wrist) - float((q - wrist) @ axis) * axis
    k_g, k_f = m.params.palm_axial_stiffness_n_per_m, m.params.fold_stiffness_n_per_m
    tension = k_g * 0.01
    fric = m.fold_friction_n(tension)
    fold = m.state.fold_m
    # the fold moved (it was not set to the grasp's offset) and stopped where the net force is the friction
    assert 0.0 < float(np.linalg.norm(fold)) < float(np.linalg.norm(fold0))
    assert float(np.linalg.norm(k_g * (x_g - fold) - k_f * fold)) == pytest.approx(fric, rel=1e-9)
    assert float(f["r"] @ axis) > 0.0 > float(f["l"] @ axis)  # the stretched palm pulls the grasps together
    assert float((f["r"] + f["l"]) @ axis) == pytest.approx(0.0, abs=1e-12)
    assert float(f["r"] @ axis) == pytest.approx(tension, rel=1e-6)
    assert np.allclose(f["r"] - float(f["r"] @ axis) * axis, -k_g * (x_g - fold))


def test_a_held_opening_that_passes_over_its_finger_is_placed_there_and_the_hold_goes_slack(monkeypatch):
    """Fig. 5's setting (the middle glove finger on the ring finger), held at the cuff and at its tip. When
    the finger manipulation reports that the opening passed over the middle fingertip, the coupling
    places it there (pushing the occupant off) and the hold exerts no more force until the grasp changes."""
    from dressbot.garments.glove import FingerStep

    c = _coupling(1, sample_fig5)
    m = c.model
    assert m.state.contains[2] == (3,)
    a, _ = _rim(c)
    tip = m.finger_tip(2)
    calls = []
    original = FingerManipulation.update

    def update(self, gl, gr):
        step = original(self, gl, gr)
        calls.append(step)
        if len(calls) == 3:
            return FingerStep(step.force_on_grippers_n, step.hand_contact_n, step.feature_m, 2, False)
        return step

    monkeypatch.setattr(FingerManipulation, "update", update)
    c.advance(0.0, 0.0, {"l": G(a, True), "r": G(tip, True)})
    assert c.mode == "finger" and c.opening_feature_m() is not None
    for k in range(1, 3):
        c.advance(0.02 * k, 0.02, {"l": G(a, True), "r": G(tip, True)})
    assert len(calls) == 3 and c.entries and c.entries[-1].entered == 2 and c.entries[-1].finger == 2
    assert m.state.contains[2] == (2,)
    f = c.advance(0.08, 0.02, {"l": G(a + 0.05, True), "r": G(tip - 0.05, True)})
    assert len(calls) == 3 and not any(v.any() for v in f.values())


GARMENT_WRITES = [(GloveModel, "pull"), (GloveModel, "set_fold"), (GloveModel, "drag_fold"),
                  (GloveModel, "relax_fold"), (GloveModel, "place_finger"), (GloveModel, "backtrack_relax"),
                  (GloveModel, "slide_finger_off"), (GloveModel, "move_free_opening"),
                  (FingerManipulation, "update")]


@pytest.mark.parametrize("method,params", [("baseline_2", {"scenario": "table1"}),
                                           ("ours", {"scenario": "misplaced", "n": 1}),
                                           ("hybrid", {"scenario": "fig5"})])
def test_task_code_never_writes_the_glove(monkeypatch, method, params):
    """Every state-changing call on the glove model comes from the world's coupling, none from task code."""
    callers: set[str] = set()
    for cls, name in GARMENT_WRITES:
        original = getattr(cls, name)

        def spy(self, *args, _original=original, **kwargs):
            callers.add(sys._getframe(1).f_globals["__name__"])
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(cls, name, spy)
    advanced_by: set[str] = set()
    original_advance = GloveCoupling.advance

    def advance_spy(self, *args, **kwargs):
        advanced_by.add(sys._getframe(1).f_globals["__name__"])
        return original_advance(self, *args, **kwargs)

    monkeypatch.setattr(GloveCoupling, "advance", advance_spy)
    cfg = {"perception": "ground_truth"}
    trial_fn(TrialSpec("t", method, 0, {**params, "robot": "kinematic", "config": cfg}))
    # the coupling writes the glove (and the glove's own methods call each other); nothing else does
    assert "dressbot.garments.glove_coupling" in callers
    assert callers <= {"dressbot.garments.glove_coupling", "dressbot.garments.glove"}
    # and the coupling is advanced by the world's step only
    assert advanced_by and all(m.startswith("dressbot.sim.") for m in advanced_by), advanced_by


def test_ground_truth_reads_are_counted_in_the_trial_record():
    r = trial_fn(TrialSpec("t", "ours", 0, {"scenario": "table1", "robot": "kinematic",
                                           "config": {"perception": "ground_truth"}}))
    reads = r.metrics["oracle_reads"]
    assert set(reads) == {"ground_truth_perception", "opening_feature"}
    assert reads["ground_truth_perception"] >= 1


@pytest.mark.slow
@pytest.mark.parametrize("method,params", [("ours", {"scenario": "misplaced", "n": 2})])
def test_image_perception_reads_no_ground_truth_and_counts_its_fallbacks(monkeypatch, method, params):
    """Outside the ground-truth ablation no perception, decision or control code reads the glove's truth:
    the oracle's counters stay at zero and the model's read-outs are reached only from the world side
    (the coupling, the camera's proxies) or from scoring."""
    from dressbot.garments.glove import GloveModel

    callers: set[str] = set()
    for name in ("skeleton", "opening_centre", "finger_tip", "wrist_opening", "palm_tip"):
        original = getattr(GloveModel, name)

        def spy(self, *args, _original=original, **kwargs):
            callers.add(sys._getframe(1).f_globals["__name__"])
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(GloveModel, name, spy)
    # seven primitives (was the 20 of the default budget): seed 0 has five base-to-tips by then (ends "opening
    # not seen", "grasp missed", "opening perceived over its fingertip"), a pulling stopped as caught and an
    # angle alignment; the other 13 repeat pulling and angle alignment (same code paths, same reads)
    r = trial_fn(TrialSpec("t", method, 0, {**params, "robot": "kinematic",
                                           "config": {"perception": "image", "max_primitives": 7}}))
    assert {s["primitive"] for s in r.metrics["sequence"]} == {"base_to_tip", "pulling", "angle_alignment"}
    assert r.metrics["oracle_reads"] == {"ground_truth_perception": 0, "opening_feature": 0}
    assert set(r.metrics["perception_fallbacks"]) >= {"component_kept", "component_layout", "feature_from_grasps"}
    # the glove's own mechanics and coupling, the world's painted proxies, and scoring
    allowed = {"dressbot.garments.glove", "dressbot.garments.glove_coupling", "dressbot.tasks.glove.scene",
               "dressbot.tasks.glove.scoring"}
    assert callers <= allowed, callers - allowed
    if method == "ours":
        b2t = [s for s in r.metrics["sequence"] if s["primitive"] == "base_to_tip"]
        assert b2t and all("true_ok" in s for s in b2t)


def test_the_library_default_backend_is_the_clis():
    import argparse

    from dressbot.tasks.glove.cli import register
    from dressbot.tasks.glove.config import GloveTaskConfig

    parser = argparse.ArgumentParser()
    register(parser)
    assert parser.parse_args(["run"]).robot == GloveTaskConfig().robot_backend == "sim"

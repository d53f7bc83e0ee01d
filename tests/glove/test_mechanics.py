"""Invariants of the glove's reduced-order mechanics."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.garments.glove import GloveModel
from dressbot.garments.tube import capstan_factor
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_misplaced, sample_table1

HAND = make_hand()


def _pull(model: GloveModel, steps: int, step_m: float = 0.0004):
    ax, x = HAND.root.axis, HAND.R[:, 0]
    g0 = model.wrist_opening()
    out = []
    for k in range(steps):
        p = g0 + step_m * k * ax
        out.append(model.pull(np.stack([p + 0.03 * x, p - 0.03 * x])))
    return out


def test_capstan_factor_grows_with_angle():
    vals = [capstan_factor(0.4, a) for a in np.linspace(0, 1.5, 10)]
    assert all(b > a for a, b in zip(vals, vals[1:], strict=False))


@pytest.mark.parametrize("seed", range(5))
def test_depths_stay_within_their_components(seed):
    m = sample_table1(HAND, seed).model(HAND)
    _pull(m, 500)
    assert 0.0 <= m.state.root_depth_m <= HAND.root.length_m + 1e-9
    for i, c in enumerate(m.state.contains):
        if c:
            assert 0.0 <= m.state.finger_depth_m[i] <= HAND.fingers[c[0]].length_m + 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_friction_opposes_the_pull(seed):
    m = sample_table1(HAND, seed).model(HAND)
    for step in _pull(m, 200):
        axial = step.force_on_grippers_n.sum(axis=0) @ HAND.root.axis
        assert axial <= 1e-9  # the pull is along +axis; the garment pulls the grippers back
        if step.sliding:
            assert -axial == pytest.approx(step.required_force_n, rel=0.05, abs=0.05)


def test_root_only_advances_under_a_pull():
    m = sample_table1(HAND, 3).model(HAND)
    depths = [m.state.root_depth_m]
    for _ in _pull(m, 100):
        depths.append(m.state.root_depth_m)
    assert all(b >= a - 1e-12 for a, b in zip(depths, depths[1:], strict=False))


def test_misplaced_finger_blocks_pulling():
    m = sample_misplaced(HAND, 0, 1).model(HAND)
    forces = [float(np.linalg.norm(s.force_on_grippers_n, axis=1).max()) for s in _pull(m, 400)]
    assert max(forces) > 5.0  # caught before reaching the wrist
    assert m.state.root_depth_m < HAND.root.length_m - 0.02


def test_aligned_glove_pulls_on():
    m = sample_table1(HAND, 3).model(HAND)  # all fingers in their own glove fingers, small fold
    assert all(c == (i,) for i, c in enumerate(m.state.contains))
    _pull(m, 420)
    errs = m.alignment_errors_m()
    assert max(errs.values()) < 0.01


def test_place_finger_counts_at_most_one_new_misplacement_resolved_per_call():
    sc = sample_misplaced(HAND, 2, 3)
    m = sc.model(HAND)
    before = len(m.state.misplaced())
    i = m.state.misplaced()[0]
    m.place_finger(i, i, push_dir=HAND.R[:, 0])
    after = len(m.state.misplaced())
    assert m.state.contains[i] == (i,)
    assert after <= before - 1


def test_a_fold_held_by_the_fingers_fit_stays_partly_folded_when_the_gripper_is_on_the_axis():
    m = sample_table1(HAND, 3).model(HAND)  # fingers in their own glove fingers
    x = HAND.R[:, 0]
    m.state.fold_m = 0.03 * x
    k_g, k_f = m.params.palm_axial_stiffness_n_per_m, m.params.fold_stiffness_n_per_m
    for _ in range(50):  # the gripper sits on the axis and keeps dragging
        f = m.drag_fold(np.zeros(3), palm_tension_n=2.0)
    fold = float(m.state.fold_m @ x)
    fric = m.fold_friction_n(2.0)
    assert fric > 0.5
    # quasi-static equilibrium: the held fabric's pull equals friction + stiffness, so the fold stays
    assert fold == pytest.approx(fric / (k_g + k_f), rel=1e-9)
    assert float(f @ x) == pytest.approx(k_g * fold, rel=1e-9)  # the fold pulls the gripper back sideways


def test_a_fold_sticks_while_the_gripper_pulls_less_than_the_friction():
    m = sample_table1(HAND, 3).model(HAND)
    x = HAND.R[:, 0]
    m.state.fold_m = 0.02 * x
    fric = m.fold_friction_n(0.0)
    k_g, k_f = m.params.palm_axial_stiffness_n_per_m, m.params.fold_stiffness_n_per_m
    # a grasp offset whose pull just balances the stiffness, within the friction: nothing moves
    g = (0.02 + (k_f * 0.02 - 0.5 * fric) / k_g) * x
    m.drag_fold(g, 0.0)
    assert np.allclose(m.state.fold_m, 0.02 * x, atol=1e-15)


def test_a_released_fold_springs_back_only_as_far_as_the_friction_lets_it():
    m = sample_table1(HAND, 3).model(HAND)
    x = HAND.R[:, 0]
    m.state.fold_m = 0.03 * x
    fric = m.fold_friction_n(0.0)
    m.relax_fold()
    assert float(m.state.fold_m @ x) == pytest.approx(fric / m.params.fold_stiffness_n_per_m, rel=1e-9)
    m2 = sample_table1(HAND, 3).model(HAND)
    m2.state.fold_m = 0.5 * fric / m2.params.fold_stiffness_n_per_m * x
    m2.relax_fold()
    assert float(m2.state.fold_m @ x) == pytest.approx(0.5 * fric / m2.params.fold_stiffness_n_per_m, rel=1e-12)


def test_resettling_brings_a_jammed_free_opening_back_to_the_finger_line_for_a_new_try():
    from dressbot.core.rng import substream

    m = sample_table1(HAND, 0).model(HAND)
    free = [i for i, c in enumerate(m.state.contains) if not c]
    assert free
    i = free[0]
    line = m.state.root_depth_m - m.palm_length_m
    m.state.opening_root_m[i] = line[i] + 0.02  # dragged 20 mm ahead of the taut line
    m.backtrack_relax(substream(0, "test"), 0.012)
    assert m.state.opening_root_m[i] == pytest.approx(line[i], abs=1e-12)
    m.params = m.params.__class__(**{**m.params.__dict__, "resettle_fraction": 0.0})
    m.state.opening_root_m[i] = line[i] + 0.02
    m.backtrack_relax(substream(0, "test"), 0.012)
    assert m.state.opening_root_m[i] == pytest.approx(line[i] + 0.02, abs=1e-12)


def test_a_jammed_fingertip_does_not_resist_pushing_the_opening_back():
    m = sample_misplaced(HAND, 0, 1).model(HAND)
    _pull(m, 400)
    assert m.jam_n().sum() > 0.0 or m.resistance_n()[0] > 5.0
    before = m.state.root_depth_m
    ax, x = HAND.root.axis, HAND.R[:, 0]
    g = m.wrist_opening() - 0.03 * ax  # the grippers moved 30 mm back
    m.pull(np.stack([g + 0.03 * x, g - 0.03 * x]))
    assert m.state.root_depth_m < before


def _held_opening_onto_tip(lateral_m: float, catch_band_m: float, i: int = 2):
    """A free glove finger opening held 4 mm in front of hand finger ``i``'s tip, ``lateral_m`` across the
    hand, moved 30 mm along the finger by its two grasps (base-to-tip); returns the opening's final depth
    along the finger and distance from its axis [m] and the peak rim contact force on the hand [N]."""
    from dataclasses import replace

    from dressbot.garments.glove import FingerManipulation
    from dressbot.garments.tube import project_on_capsule

    sc = sample_table1(HAND, 0)
    st = sc.state.copy()
    st.contains = [()] * 5
    m = GloveModel(HAND, replace(sc.params, opening_catch_band_m=catch_band_m, finger_radius_ratio=(1.05,) * 5), st)
    f = HAND.fingers[i]
    xi0 = f.tip_array - 0.004 * f.axis + lateral_m * HAND.R[:, 0]
    m.move_free_opening(i, xi0)
    gl, gr = xi0 + 0.03 * f.axis, xi0 - 0.03 * f.axis
    fm = FingerManipulation(m, i, gl, gr, 1.0)
    peak = 0.0
    for k in range(100):
        step = fm.update(gl + 0.0003 * k * f.axis, gr + 0.0003 * k * f.axis)
        peak = max(peak, step.hand_contact_n)
    pr = project_on_capsule(fm.xi, f)
    return pr.depth_m, float(np.linalg.norm(pr.lateral)), peak


def test_a_rim_far_off_the_axis_slides_past_the_tip_and_one_within_the_catching_band_is_held():
    band = 0.0014  # about the fitted band (docs/cloth.md)
    # 9 and 12 mm off the axis (beyond r + c + b - rho ~ 6.8 mm): the tip pushes the rim aside, it passes
    # beside the finger untouched; a rim that caught until r + c + rho (the rigid ring) is held by the tip
    for off in (0.009, 0.012):
        depth, lateral, peak = _held_opening_onto_tip(off, band)
        assert depth > 0.0 and peak == 0.0 and lateral > off - 1e-3, off
        _, lateral_rigid, peak_rigid = _held_opening_onto_tip(off, 0.05)
        assert peak_rigid > 0.1 and lateral_rigid < lateral - 0.004, off
    # 6 mm off (inside the band): the rounded tip holds the rim and centres it, as the rigid ring did
    _, lateral, peak = _held_opening_onto_tip(0.006, band)
    assert peak > 0.1 and lateral < 0.0065
    assert _held_opening_onto_tip(0.006, 0.05) == pytest.approx(_held_opening_onto_tip(0.006, band))

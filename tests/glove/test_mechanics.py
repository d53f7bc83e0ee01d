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

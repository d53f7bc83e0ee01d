"""The flex glove on the seed 000 hand: built from the reduced-order state, read back, pinched, diverging."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pytest

from dressbot.core.errors import InputError, SimulationDiverged
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.flex.glove import FlexGloveCoupling, FlexGloveSpec, finger_outcome, tube_triangles, tube_vertices
from dressbot.garments.flex.tube import FlexMaterial
from dressbot.garments.glove import GloveModel
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scenario import sample_table1

#: a partial glove on a coarse mesh: the palm tube and the middle glove finger (~100 vertices)
SMALL = FlexGloveSpec(fingers=(2,), n_around_finger=8, n_along_finger=3, n_around_palm=12, n_along_palm=3)


class _G(NamedTuple):
    p_world_m: np.ndarray
    closed: bool


def _model(seed: int = 1) -> GloveModel:
    return sample_table1(make_hand(), seed).model(make_hand())


def test_mesh_and_spec() -> None:
    v = tube_vertices(np.zeros(3), np.array([0.0, 0.0, 0.05]), np.array([1.0, 0.0, 0.0]), (0.02, 0.03), 0.01, 8, 3,
                      cap=True)
    assert v.shape == (8 * 3 + 1, 3)
    np.testing.assert_allclose(v[0], [0.03, 0.0, 0.0], atol=1e-12)  # vertex 0 on +lateral, its half width
    np.testing.assert_allclose(v[4], [-0.02, 0.0, 0.0], atol=1e-12)
    tri = tube_triangles(8, 3, cap=True)
    assert tri.shape == (2 * 8 * 2 + 8, 3) and tri.max() == 8 * 3
    with pytest.raises(InputError, match="fingers"):
        FlexGloveSpec(fingers=(5,))


def test_the_cloth_starts_in_the_reduced_order_state_and_reads_it_back() -> None:
    model = _model(1)  # seed 1: every glove finger on its own finger
    before = list(model.state.contains)
    root = model.state.root_depth_m
    g = FlexGloveCoupling(model, ("left", "right"), SMALL)
    assert model.state.contains == before
    assert g.outcomes == {2: "entered"}
    assert abs(model.state.root_depth_m - root) < 0.002


def test_a_closing_gripper_pinches_the_cuff_and_drags_it_towards_the_wrist() -> None:
    model = _model(1)
    g = FlexGloveCoupling(model, ("left", "right"), SMALL)
    edges = model.rim_edges()
    start = model.state.root_depth_m
    g.advance(0.0, 0.02, {"left": _G(edges[0], True), "right": _G(edges[1], True)})
    assert g.holds("left") and g.holds("right")
    axis = model.hand.root.axis  # tip -> wrist
    f = {}
    for k in range(1, 26):  # 25 mm towards the wrist at 5 cm/s
        p = edges + 0.001 * k * axis
        f = g.advance(0.02 * k, 0.02, {"left": _G(p[0], True), "right": _G(p[1], True)})
    assert model.state.root_depth_m > start + 0.015  # the opening followed the grippers
    assert g.outcomes[2] == "entered"
    # the cloth resists: it pulls the grippers back towards the fingertips, not along the motion
    assert float((f["left"] + f["right"]) @ axis) < 0.0
    g.advance(0.6, 0.02, {"left": _G(edges[0], False), "right": _G(edges[1], False)})
    assert not g.holds("left") and not g.holds("right")


def test_a_closed_gripper_far_from_the_cloth_holds_nothing() -> None:
    model = _model(1)
    g = FlexGloveCoupling(model, ("left", "right"), SMALL)
    far = model.hand.root.base_array + np.array([0.0, 0.0, 0.3])
    g.advance(0.0, 0.02, {"left": _G(far, True), "right": _G(far, False)})
    assert not g.holds("left")
    assert g.events[-1][2] == "left: nothing in reach"


def test_divergence_ends_the_cloth_with_a_named_error() -> None:
    # soft edges (0.5 s time constant) and a grasp jerked 0.3 m in one 20 ms step: the fabric tears apart
    model = _model(1)
    g = FlexGloveCoupling(model, ("left", "right"), SMALL, FlexMaterial(edge_timeconst_s=0.5))
    edges = model.rim_edges()
    g.advance(0.0, 0.02, {"left": _G(edges[0], True), "right": _G(edges[1], True)})
    jerk = edges + 0.3 * model.hand.root.axis
    with pytest.raises(SimulationDiverged, match="stretched"):
        for k in range(1, 10):
            g.advance(0.02 * k, 0.02, {"left": _G(jerk[0], True), "right": _G(edges[1], True)})
    assert g.diverged and g.events[-1][1] == "garment_diverged"
    with pytest.raises(SimulationDiverged):  # stays diverged
        g.advance(1.0, 0.02, {"left": _G(jerk[0], True), "right": _G(edges[1], True)})


def test_finger_outcome_classes() -> None:
    finger = BodyCapsule("f", (0.0, 0.0, -0.08), (0.0, 0.0, 0.0), 0.009)  # tip at the origin, axis -z (tip->base)
    a = 2 * np.pi * np.arange(8) / 8
    ring = np.stack([0.011 * np.cos(a), 0.011 * np.sin(a), np.zeros(8)], axis=1)
    length = 0.06
    assert finger_outcome(ring - [0, 0, 0.02], np.zeros(3), length, finger, (3,), 3, 0.011) == "entered"
    assert finger_outcome(ring - [0, 0, 0.02], np.zeros(3), length, finger, (2,), 3, 0.011) == "on_other"
    cap_beyond = np.array([0.0, 0.0, 0.065])
    assert finger_outcome(ring + [0, 0, 0.005], cap_beyond, length, finger, (), 3, 0.011) == "caught"
    assert finger_outcome(ring + [0.04, 0, -0.01], cap_beyond + [0.04, 0, 0], length, finger, (), 3,
                          0.011) == "slid_off"
    assert finger_outcome(ring + [0, 0, 0.005], np.array([0.0, 0.0, 0.015]), length, finger, (), 3,
                          0.011) == "folded"


def test_cloth_segments_follow_the_tubes() -> None:
    model = _model(1)
    g = FlexGloveCoupling(model, ("left", "right"), SMALL)
    segs = g.cloth_segments()
    assert list(segs) == g.cloth_segment_names()
    assert len(segs) == (SMALL.n_along_palm - 1) + SMALL.n_along_finger  # palm ring pairs; finger + its cap
    a, _, r = segs["cloth_palm_0"]
    np.testing.assert_allclose(a, g.vertices_world()[:SMALL.n_around_palm].mean(axis=0))
    assert 0.02 < r < 0.1  # the wrist opening: between the palm rays' half height and the hand's half width


def test_the_opening_feature_is_the_rim_of_the_pinched_glove_finger() -> None:
    model = _model(1)
    g = FlexGloveCoupling(model, ("left", "right"), SMALL)
    assert g.opening_feature_m() is None
    tip = model.finger_tip(2)  # the middle glove finger's far end: pinch it
    g.advance(0.0, 0.02, {"left": _G(tip, True), "right": _G(tip + 0.3, False)})
    assert g.holds("left")
    rim = g.vertices_world()[g.parts[1].rim].mean(axis=0)
    np.testing.assert_allclose(g.opening_feature_m(), rim)


def test_pictures_draw_the_flex_glove_from_its_cloth() -> None:
    from dressbot.experiments.filmstrip import FLEX_GLOVE_RGBA, _flex_shapes

    g = FlexGloveCoupling(_model(), ("left", "right"), SMALL)
    shapes = _flex_shapes(g)
    segs = g.cloth_segments()
    assert len(shapes) == len(segs) == len(g.cloth_segment_names())
    for (a, b, r, rgba), (a2, b2, r2) in zip(shapes, segs.values(), strict=True):
        assert rgba == FLEX_GLOVE_RGBA and r == r2 and np.array_equal(a, a2) and np.array_equal(b, b2)

"""conditions_check and Algorithm 1 (seed 000 §III-C) on constructed states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.tasks.glove.config import ConditionsConfig
from dressbot.tasks.glove.decision import (
    Component,
    Conditions,
    Observation,
    Primitive,
    conditions_check,
    select_action,
)

CFG = ConditionsConfig()
NAMES = ("wrist", "thumb", "index", "middle", "ring", "little")


def _tree(root_c1=(0.0, 0.0, 0.1)) -> tuple[Component, ...]:
    comps = [Component("wrist", 0, 0, np.array(root_c1), np.zeros(3), np.zeros(3), np.array([0, 0, 0.18]),
                       (Primitive.PULLING, Primitive.ANGLE_ALIGNMENT))]
    for k in range(1, 6):
        comps.append(Component(NAMES[k], k, 1, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
                               (Primitive.BASE_TO_TIP,)))
    return tuple(comps)


def _obs(force=0.0, root_around=True, angle_deg=0.0, finger_around=None, misplaced=(), root_c1=(0, 0, 0.1)):
    finger_around = finger_around or {}
    conds = {"wrist": Conditions(root_around, False, math.radians(angle_deg))}
    for k in range(1, 6):
        n = NAMES[k]
        conds[n] = Conditions(finger_around.get(n, True), n in misplaced, 0.0)
    return Observation(_tree(root_c1), conds, force)


def test_pulling_when_around_not_caught_nothing_misplaced():
    obs = _obs()
    assert conditions_check(obs.components[0], obs, CFG) is Primitive.PULLING


def test_no_pulling_when_a_lower_component_is_misplaced():
    obs = _obs(finger_around={"ring": False}, misplaced=("ring",))
    assert conditions_check(obs.components[0], obs, CFG) is None
    assert conditions_check(obs.components[4], obs, CFG) is Primitive.BASE_TO_TIP


def test_angle_alignment_when_caught_and_folded():
    obs = _obs(force=CFG.caught_force_n + 0.1, angle_deg=CFG.folded_angle_deg + 1)
    assert conditions_check(obs.components[0], obs, CFG) is Primitive.ANGLE_ALIGNMENT


def test_caught_but_not_folded_gives_no_root_action():
    obs = _obs(force=CFG.caught_force_n + 0.1, angle_deg=CFG.folded_angle_deg - 1)
    assert conditions_check(obs.components[0], obs, CFG) is None


def test_base_to_tip_only_when_not_around():
    obs = _obs(finger_around={"index": False})
    assert conditions_check(obs.components[2], obs, CFG) is Primitive.BASE_TO_TIP
    assert conditions_check(obs.components[3], obs, CFG) is None


def test_aligned_root_needs_no_pulling():
    obs = _obs(root_c1=(0.0, 0.0, 0.0))
    assert conditions_check(obs.components[0], obs, CFG) is None


@pytest.mark.parametrize("force", [0.0, 6.0])
@pytest.mark.parametrize("angle", [0.0, 30.0])
@pytest.mark.parametrize("around", [True, False])
def test_at_most_one_primitive_per_component(force, angle, around):
    obs = _obs(force=force, root_around=around, angle_deg=angle)
    comp = obs.components[0]
    applicable = []
    for prim in Primitive:
        only = Component(comp.name, comp.index, comp.depth, comp.c1, comp.c2, comp.b1, comp.b2, (prim,))
        if conditions_check(only, obs, CFG) is not None:
            applicable.append(prim)
    assert len(applicable) <= 1


def test_algorithm1_prefers_lower_depth():
    obs = _obs(finger_around={"index": False})  # root pulling valid and one finger base-to-tip
    sel = select_action(obs, CFG, lambda a, c: pytest.fail("F must not be called"))
    assert sel is not None and sel.primitive is Primitive.PULLING and sel.depth == 0


def test_algorithm1_goes_deeper_when_root_has_no_action_and_takes_argmax():
    obs = _obs(force=6.0, finger_around={"index": False, "ring": False, "little": False})
    values = {"index": 10.0, "ring": 42.0, "little": 5.0}
    sel = select_action(obs, CFG, lambda a, c: values[c.name])
    assert sel is not None and sel.component.name == "ring" and sel.depth == 1
    assert {n for _, n, _ in sel.candidates} == set(values)


def test_algorithm1_single_candidate_skips_alignment_function():
    obs = _obs(force=6.0, finger_around={"middle": False})
    sel = select_action(obs, CFG, lambda a, c: pytest.fail("F must not be called"))
    assert sel is not None and sel.component.name == "middle"


def test_algorithm1_terminates_when_nothing_is_valid():
    assert select_action(_obs(root_c1=(0, 0, 0)), CFG, lambda a, c: 0.0) is None

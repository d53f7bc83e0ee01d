"""The glove's image perception places each opening where the rendered glove has it (issue 12, item 5;
docs/glove.md, fifth session): a painted capsule's end cap reaches one radius beyond its opening, and
taking the extreme painted points as the opening put every perceived opening ~6 mm towards the wrist.

The frames are rendered by the world's camera (MuJoCo, the trial's first frame); the true skeleton is
read from the glove model by the test only, as the expected value."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.perception import NAMES
from dressbot.tasks.glove.trial import make_scenario
from dressbot.tasks.glove.world import GloveWorld

#: the perceived opening's error along its glove finger, median over the seen components / any one [m]
#: (the depth image and the 1 % trim leave ~1 mm; the old end-cap bias was -4 to -10 mm, median -6 mm)
MEDIAN_TOL_M = 0.002
ONE_TOL_M = 0.0045


def _errors(seed: int) -> tuple[list[float], list[float], int]:
    hand = make_hand()
    model = make_scenario({}, seed).model(hand)
    world = GloveWorld(hand, model, GloveTaskConfig(), seed)  # image perception, the torso camera
    try:
        perceived = world.perception.skeleton()
        feature = world.perception.opening_feature(2)  # eq. (4)'s feature of the middle glove finger
    finally:
        world.close()
    true = model.skeleton()
    along, lateral = [], []
    for k, name in enumerate(NAMES):
        if world.perception.ages_s.get(name) != 0.0:  # not segmented in this frame
            continue
        c1, c2 = true[f"c_{k + 1}_1"], true[f"c_{k + 1}_2"]
        u = (c2 - c1) / np.linalg.norm(c2 - c1)
        d = perceived[f"c_{k + 1}_1"] - c1
        along.append(float(d @ u))
        lateral.append(float(np.linalg.norm(d - (d @ u) * u)))
    n_feature = 0
    if feature is not None:
        c1, c2 = true["c_4_1"], true["c_4_2"]
        u = (c2 - c1) / np.linalg.norm(c2 - c1)
        along.append(float((feature - c1) @ u))
        n_feature = 1
    return along, lateral, n_feature


@pytest.mark.parametrize("seed", [0, 3])
def test_perceived_openings_are_not_biased_towards_the_wrist(seed):
    along, lateral, _ = _errors(seed)
    assert len(along) >= 4  # most components are seen in the first frame
    assert abs(float(np.median(along))) < MEDIAN_TOL_M, along
    assert max(abs(a) for a in along) < ONE_TOL_M, along
    assert max(lateral) < 0.005, lateral

"""Reaching regions (pi_k >= 1/K) and the eq. (4) component choice."""

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.usermodel import Region, choose_component, component_regions


def test_regions_rule_threshold_one_over_k():
    r = component_regions([0.4, 0.25, 0.2, 0.15])  # 1/K = 0.25
    assert r == [Region.WITHOUT_DIFFICULTY, Region.WITHOUT_DIFFICULTY, Region.WITH_DIFFICULTY,
                 Region.WITH_DIFFICULTY]
    assert component_regions([1.0]) == [Region.WITHOUT_DIFFICULTY]
    assert component_regions([0.5, 0.5]) == [Region.WITHOUT_DIFFICULTY] * 2


def test_regions_reject_non_distribution():
    with pytest.raises(InputError):
        component_regions([0.5, 0.6])


def test_choose_component_eq4_weighted_and_nearest():
    means = np.array([[0.0, 0, 0], [0.2, 0, 0], [1.0, 0, 0], [0.05, 0, 0]])
    weights = np.array([0.5, 0.3, 0.1, 0.1])  # 1/K = 0.25 -> components 0, 1 without difficulty
    hand = np.array([0.1, 0.0, 0.0])
    c = choose_component(hand, weights, means)
    # pi d: 0.05, 0.03 -> component 1
    assert c.component == 1 and c.region == Region.WITHOUT_DIFFICULTY and not c.fallback
    np.testing.assert_allclose(c.target, means[1])
    assert c.distance_m == pytest.approx(np.linalg.norm(c.offset)) == pytest.approx(0.1)
    rehab = choose_component(hand, weights, means, region=Region.WITH_DIFFICULTY)
    assert rehab.component == 3 and rehab.region == Region.WITH_DIFFICULTY  # 0.1*0.05 < 0.1*0.9
    assert choose_component([0.02, 0, 0], weights, means, weighted=False).component == 0


def test_rehabilitation_falls_back_when_no_difficult_region():
    c = choose_component([0, 0, 0], [0.5, 0.5], [[0.1, 0, 0], [0.3, 0, 0]], region=Region.WITH_DIFFICULTY)
    assert c.fallback and c.region == Region.WITHOUT_DIFFICULTY

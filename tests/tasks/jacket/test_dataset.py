"""Top-view data sets: deterministic per seed, bad input rejected."""


import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.jacket.dataset import DatasetConfig, generate_frames


def test_generator_is_deterministic_per_seed():
    a = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=5))]
    b = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=5))]
    c = [f for f, _ in generate_frames(DatasetConfig(n_frames=3, seed=6))]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.depth_m, y.depth_m)
        np.testing.assert_array_equal(x.rgb, y.rgb)
    assert not np.array_equal(a[0].depth_m, c[0].depth_m)


def test_bad_motion_rejected():
    with pytest.raises(InputError, match="motion"):
        list(generate_frames(DatasetConfig(n_frames=1, motion="E")))

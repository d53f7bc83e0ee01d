"""Table II forests cached on disk by the content hash of their training."""

import numpy as np

from dressbot.perception.forest import ForestConfig, PixelSamples, RandomisedForest
from dressbot.tasks.jacket.table2 import cached_fit, forest_key


def _samples(label_shift=0):
    n = 6
    return PixelSamples(np.zeros(n, np.int64), np.arange(n, dtype=np.int64), np.arange(n, dtype=np.int64),
                        np.full(n, 1.5, np.float32), (np.arange(n, dtype=np.int64) + label_shift) % 3)


def test_key_changes_with_every_part_of_the_training():
    base = forest_key(["a", "b"], _samples(), ForestConfig(), (0, 21, 30, 10), 8)
    assert base == forest_key(["a", "b"], _samples(), ForestConfig(), (0, 21, 30, 10), 8)
    others = {forest_key(["a", "c"], _samples(), ForestConfig(), (0, 21, 30, 10), 8),
              forest_key(["a", "b"], _samples(1), ForestConfig(), (0, 21, 30, 10), 8),
              forest_key(["a", "b"], _samples(), ForestConfig(max_depth=7), (0, 21, 30, 10), 8),
              forest_key(["a", "b"], _samples(), ForestConfig(), (0, 21, 30, 20), 8)}
    assert base not in others and len(others) == 4


def test_cached_fit_trains_once_and_reuses(tmp_path):
    calls = []

    def fit():
        calls.append(1)
        f = RandomisedForest(ForestConfig(max_depth=3), random_state=0)
        f.n_classes_ = 3
        return f

    f1, hit1 = cached_fit("k1", tmp_path, fit)
    f2, hit2 = cached_fit("k1", tmp_path, fit)
    assert (hit1, hit2) == (False, True) and len(calls) == 1
    assert f2.config == f1.config and f2.n_classes_ == 3
    (tmp_path / "k2.pkl").write_bytes(b"not a pickle")  # a broken entry is trained again and replaced
    _, hit3 = cached_fit("k2", tmp_path, fit)
    assert not hit3 and len(calls) == 2
    assert cached_fit("k2", tmp_path, fit)[1]
    _, hit4 = cached_fit("k1", None, fit)  # no cache: always trains
    assert not hit4 and len(calls) == 3

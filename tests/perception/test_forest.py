"""Randomised decision forest: numba path = numpy reference, learning, determinism."""

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.perception.depth_features import DepthStack
from dressbot.perception.forest import ForestConfig, PixelSamples, RandomisedForest


def _toy(n_img=6, seed=0):
    """Images with a near square (class 0) left of a far square (class 1), at random places."""
    rng = np.random.default_rng(seed)
    st = DepthStack()
    I, R, C, D, Y = [], [], [], [], []
    for i in range(n_img):
        img = np.zeros((60, 80), np.float32)
        r0, c0 = rng.integers(5, 25), rng.integers(5, 30)
        img[r0 : r0 + 20, c0 : c0 + 15] = 1.0
        img[r0 : r0 + 20, c0 + 15 : c0 + 30] = 1.3
        st.append(img)
        rr, cc = np.nonzero(img > 0)
        I.append(np.full(rr.size, i))
        R.append(rr)
        C.append(cc)
        D.append(img[rr, cc])
        Y.append((img[rr, cc] > 1.1).astype(np.int64))
    s = PixelSamples(np.concatenate(I), np.concatenate(R), np.concatenate(C),
                     np.concatenate(D).astype(np.float32), np.concatenate(Y))
    return st, s


CFG = ForestConfig(max_depth=6, n_features=40, n_thresholds=5, max_offset_px_m=20.0)


def test_numba_and_numpy_paths_grow_identical_trees():
    pytest.importorskip("numba")
    st, s = _toy()
    a = RandomisedForest(CFG, random_state=3, backend="numba").fit(st, s, 2)
    b = RandomisedForest(CFG, random_state=3, backend="numpy").fit(st, s, 2)
    ta, tb = a.trees_[0], b.trees_[0]
    np.testing.assert_array_equal(ta.left, tb.left)
    np.testing.assert_array_equal(ta.theta, tb.theta)
    np.testing.assert_array_equal(ta.tau, tb.tau)
    np.testing.assert_array_equal(a.predict(st, s), b.predict(st, s))


def test_learns_a_depth_separable_task_and_generalises():
    st, s = _toy(8, seed=1)
    f = RandomisedForest(CFG, random_state=0).fit(st, s, 2)
    st2, s2 = _toy(4, seed=9)
    assert (f.predict(st2, s2) == s2.label).mean() > 0.95


def test_depth_limit_leaf_distributions_and_determinism():
    st, s = _toy()
    cfg = ForestConfig(max_depth=3, n_features=20, n_thresholds=4, max_offset_px_m=20.0, n_trees=2)
    f = RandomisedForest(cfg, random_state=7).fit(st, s, 2)
    g = RandomisedForest(cfg, random_state=7).fit(st, s, 2)
    for t, u in zip(f.trees_, g.trees_, strict=True):
        assert t.depth <= 3
        leaves = t.left < 0
        np.testing.assert_allclose(t.dist[leaves].sum(axis=1), 1.0, atol=1e-6)
        np.testing.assert_array_equal(t.tau, u.tau)
    p = f.predict_proba(st, s)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-5)


def test_node_sample_cap_still_routes_every_pixel():
    st, s = _toy()
    f = RandomisedForest(ForestConfig(max_depth=4, n_features=30, n_thresholds=5, max_offset_px_m=20.0,
                                      max_node_samples=200), random_state=0).fit(st, s, 2)
    t = f.trees_[0]
    root = t.dist[0]
    assert root.sum() == pytest.approx(1.0)
    assert (f.predict(st, s) == s.label).mean() > 0.9


def test_bad_labels_and_unfitted_rejected():
    st, s = _toy(2)
    with pytest.raises(InputError, match="label"):
        RandomisedForest(CFG).fit(st, s, 1)
    with pytest.raises(InputError, match="fit"):
        RandomisedForest(CFG).predict(st, s)


@pytest.mark.parametrize("n_trees", [1, 3])
def test_predict_is_the_argmax_of_the_averaged_distribution(n_trees):
    st, s = _toy(5, seed=2)
    cfg = ForestConfig(max_depth=5, n_features=20, n_thresholds=4, max_offset_px_m=20.0, n_trees=n_trees)
    f = RandomisedForest(cfg, random_state=1).fit(st, s, 2)
    st2, s2 = _toy(3, seed=6)
    np.testing.assert_array_equal(f.predict(st2, s2), np.argmax(f.predict_proba(st2, s2), axis=1))

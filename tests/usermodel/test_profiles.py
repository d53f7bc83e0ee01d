"""User profiles in the shared store: fit, reload, online update."""

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.usermodel.profiles import load_joint_model, update_profile
from dressbot.usermodel.store import ProfileStore


def _obs(rng, n, centre):
    J = np.tile(np.asarray(centre, float), (n, 8, 1)) + rng.normal(0, 0.02, (n, 8, 3))
    J[::7, 3] = np.nan  # a joint not seen in some frames
    return J


def test_profile_round_trip_and_online_update(tmp_path):
    store = ProfileStore(tmp_path / "p.sqlite3")
    rng = np.random.default_rng(0)
    p1 = update_profile(store, "ana", _obs(rng, 200, [0.6, -0.3, 0.1]))
    m1 = load_joint_model(store, "ana", "r_hand")
    assert m1.n_samples == 200 and m1.weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(m1.means[np.argmax(m1.weights)], [0.6, -0.3, 0.1], atol=0.02)
    # new observations in another place: the model adapts, the history grows
    p2 = update_profile(store, "ana", _obs(rng, 200, [0.6, -0.6, 0.1]))
    m2 = load_joint_model(store, "ana", "r_hand")
    assert p2["n_updates"] == 2 and p1["n_updates"] == 1
    assert m2.n_samples == 400
    assert np.min(np.linalg.norm(m2.means - [0.6, -0.6, 0.1], axis=1)) < 0.03
    assert store.read("ana", "jacket").revision == 2


def test_history_is_bounded_and_bad_joint_rejected(tmp_path):
    store = ProfileStore(tmp_path / "p.sqlite3")
    rng = np.random.default_rng(1)
    update_profile(store, "bo", _obs(rng, 100, [0.5, 0, 0]), max_history=150)
    p = update_profile(store, "bo", _obs(rng, 100, [0.5, 0, 0]), max_history=150)
    assert len(p["history"]) == 150
    with pytest.raises(InputError, match="joint"):
        load_joint_model(store, "bo", "nose")

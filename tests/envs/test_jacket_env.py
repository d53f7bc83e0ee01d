"""The jacket task as a Gymnasium env: the checker, determinism, the user's cues, and seed 003's system as a
policy, against the CLI trial."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dressbot.envs  # noqa: F401  (registers the ids)
from dressbot.core.errors import InputError
from dressbot.envs import ControllerPolicy
from dressbot.tasks.jacket.trial import TrialConfig, run_trial

#: the fast configuration: kinematic Baxter, the start pose from the true part labels (no forest)
KW: dict[str, Any] = {"robot": "kinematic", "mode": "naive"}


def make(**kw: Any) -> gym.Env:
    return gym.make("dressbot/JacketDressing-v0", **{**KW, **kw})


@pytest.mark.filterwarnings("ignore:.*(normalized|infinity).*:UserWarning")
def test_env_checker_passes() -> None:
    env = make(max_episode_s=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_reset_is_deterministic_by_seed_and_the_action_ends_with_the_cues() -> None:
    env = make(max_episode_s=1.0)
    assert env.action_space.shape == (14 + 2,)
    np.testing.assert_array_equal(env.action_space.low[-2:], [0.0, 0.0])
    a, ia = env.reset(seed=2)
    b, ib = env.reset(seed=2)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert ia == ib
    mu2 = env.unwrapped.task.trial.mu
    env.reset(seed=3)
    assert env.unwrapped.task.trial.mu != mu2  # the friction draw depends on the seed
    env.close()


def test_a_reach_cue_moves_the_user_and_a_zero_action_does_not() -> None:
    env = make(reward="dense")
    _, info = env.reset(seed=1)
    user = env.unwrapped.task.trial.user
    q0 = user.q.copy()
    act = np.zeros(env.action_space.shape)
    env.step(act)
    np.testing.assert_array_equal(user.q, q0)
    act[-2] = 1.0  # reach_right: the arms are still at the start pose, far from the armhole
    _, r, term, _, info2 = env.step(act)
    assert not np.array_equal(user.q, q0)
    assert not term and info2["success"] is False
    # the hand does not get into an armhole held at the start pose: the whole arm is still to go
    assert info2["error_m"] == pytest.approx(info["error_m"], abs=1e-9)
    env.close()


def test_bad_arguments_are_clear_errors() -> None:
    with pytest.raises(InputError, match="mode"):
        gym.make("dressbot/JacketDressing-v0", mode="magic")
    with pytest.raises(InputError, match="forest"):
        gym.make("dressbot/JacketDressing-v0", oracle_labels=False)


def _run_policy(seed: int, limitation: float) -> tuple[dict[str, Any], float, Any]:
    env = make(max_episode_s=60.0, limitation=limitation)
    obs, _ = env.reset(seed=seed)
    policy = ControllerPolicy(env)
    info: dict[str, Any] = {"success": False}
    t_end_s = 0.0
    try:
        while (action := policy(obs)) is not None:
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
        t_end_s = float(obs["time"][0])
        if policy.finished:  # the controller cued the user after its last step: one hold step reads the end
            obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    finally:
        policy.close()
        result = env.unwrapped.task.result
        env.close()
    return info, t_end_s, result


# seed 1 (limitation 0.5): dressed at 20.0 s; seed 3 (kinematic, naive placement): since the sixth session's
# refolded plan (tasks/jacket/plan.py) the right armhole slides off over the hand in step 3 (23.9 s); the
# episode ends there (the env's rule), the CLI trial runs on to step 6, not dressed (before: the armhole
# was caught and the monitor's force limit stopped the robot in step 4, which both ended alike)
@pytest.mark.slow
@pytest.mark.parametrize(("seed", "success"), [(1, True), (3, False)])
def test_seed_003_system_as_a_policy_gives_the_cli_trial_outcome(seed: int, success: bool) -> None:
    cfg = TrialConfig(mode="naive", right_limitation=0.5, oracle_labels=True, robot="kinematic")
    cli = run_trial(seed, cfg, None, None, None)
    assert cli.success is success
    info, t_end_s, result = _run_policy(seed, 0.5)
    assert info["success"] is cli.success
    if cli.metrics.get("slid_off"):  # the episode ended when the armhole came off, before the controller did
        assert info["ending"] == "right_slid_off" and result is None and t_end_s < cli.metrics["simulated_time_s"]
        return
    # the controller's own record of the episode is the CLI trial's, event for event
    assert result.success is cli.success and result.events == cli.events
    assert t_end_s == pytest.approx(cli.metrics["simulated_time_s"], abs=1e-9)
    if success:
        assert info["ending"] == "success"
    else:
        assert cli.metrics["failure"] == "force_limit" and info["ending"] == "safety_stop"


def test_a_stored_profile_gives_the_env_the_users_hand_model_and_an_unknown_user_a_clear_error(tmp_path) -> None:
    from dressbot.envs.jacket import make_jacket_spec
    from dressbot.usermodel.profiles import load_joint_model, update_profile
    from dressbot.usermodel.store import ProfileStore, UnknownProfileError

    store_path = tmp_path / "profiles.sqlite3"
    store = ProfileStore(store_path)
    rng = np.random.default_rng(0)
    centres = np.array([[0.5, 0.0, 0.9], [0.6, 0.1, 0.8]])  # two clusters of the right hand [m]
    joints = np.repeat(rng.normal(0.0, 0.02, (200, 1, 3)), 8, axis=1) + centres[rng.integers(0, 2, 200)][:, None]
    update_profile(store, "someone", joints)
    want = load_joint_model(store, "someone", "r_hand")
    spec = make_jacket_spec(mode="personalised", robot="kinematic", store_path=store_path, user="someone")
    assert spec.hand_weights is not None and spec.hand_means is not None
    np.testing.assert_array_equal(spec.hand_weights, want.weights)
    np.testing.assert_array_equal(spec.hand_means, want.means)
    with pytest.raises(UnknownProfileError):
        make_jacket_spec(mode="personalised", store_path=store_path, user="nobody")
    with pytest.raises(InputError, match="not both"):
        make_jacket_spec(store_path=store_path, user="someone", hand_weights=want.weights, hand_means=want.means)
    with pytest.raises(InputError, match="needs store_path"):
        make_jacket_spec(user="someone")
    with pytest.raises(InputError, match="is not a file"):
        make_jacket_spec(store_path=tmp_path / "missing.sqlite3", user="someone")

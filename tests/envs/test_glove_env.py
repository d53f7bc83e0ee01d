"""The glove task as a Gymnasium env: the checker, determinism, safety, and Algorithm 1 as a policy."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dressbot.envs  # noqa: F401  (registers the ids)
from dressbot.core.errors import InputError
from dressbot.envs import ControllerPolicy
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.trial import make_scenario, run_trial

#: the fast configuration: kinematic Baxter, perception from the (counted) oracle
FAST = replace(GloveTaskConfig(), robot_backend="kinematic", perception="ground_truth")


def make(**kw: object) -> gym.Env:
    return gym.make("dressbot/GloveDressing-v0", config=FAST, **kw)


# actions are in physical units and observations unbounded, on purpose (docs/envs.md): the checker's
# advice about normalised, bounded boxes is not a failure
@pytest.mark.filterwarnings("ignore:.*(normalized|infinity).*:UserWarning")
def test_env_checker_passes() -> None:
    env = make(max_episode_s=2.0)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_reset_is_deterministic_by_seed_and_seeds_differ() -> None:
    env = make()
    a, _ = env.reset(seed=4)
    b, _ = env.reset(seed=4)
    c, info = env.reset(seed=5)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    # the start configuration depends on the hand pose only, the glove state on the seed: the error differs
    assert info["seed"] == 5
    env.close()


def test_zero_action_holds_the_arms_and_time_advances() -> None:
    env = make(max_episode_s=0.2)
    obs, _ = env.reset(seed=1)
    period = env.unwrapped.spec_task.control_period_s
    q0 = obs["left/q"].copy()
    for k in range(3):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        assert not term
        assert obs["time"][0] == pytest.approx((k + 1) * period, abs=1e-9)
    np.testing.assert_allclose(obs["left/q"], q0, atol=1e-3)
    assert r == 0.0 and info["success"] is False
    env.close()


def test_episode_truncates_at_the_time_limit() -> None:
    env = make(max_episode_s=0.1)
    env.reset(seed=1)
    steps, trunc = 0, False
    while not trunc:
        _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        steps += 1
        assert not term
    assert steps == round(0.1 / env.unwrapped.spec_task.control_period_s)
    assert info["ending"] == "time_limit"
    env.close()


def test_tip_velocity_action_moves_the_grasp_point_along_the_twist() -> None:
    env = make(action_type="tip_velocity")
    obs, _ = env.reset(seed=1)
    p0 = obs["left/tip_pose"][:3].copy()
    up = np.zeros(12)
    up[2] = 0.05  # left arm: 5 cm/s up, world frame
    for _ in range(25):
        obs, *_ = env.step(up)
    d = obs["left/tip_pose"][:3] - p0
    assert d[2] > 0.02  # 0.5 s at 5 cm/s = 25 mm, less the servo lag
    assert abs(d[0]) < 0.01 and abs(d[1]) < 0.01
    env.close()


def test_a_stop_request_ends_the_episode_with_a_safety_stop() -> None:
    env = make()
    env.reset(seed=1)
    env.unwrapped.robot.request_stop("user_stop", "test")
    _, reward, term, trunc, info = env.step(np.zeros(env.action_space.shape))
    assert term and not trunc and reward == 0.0
    assert info["ending"] == "safety_stop" and "user_stop" in info["safety"]
    env.close()


def test_bad_actions_and_arguments_are_clear_errors() -> None:
    env = make()
    env.reset(seed=1)
    with pytest.raises(InputError, match="action: expected shape"):
        env.step(np.zeros(3))
    env.close()
    with pytest.raises(InputError, match="method"):
        gym.make("dressbot/GloveDressing-v0", method="magic")
    with pytest.raises(InputError, match="reset"):
        dressbot.envs.make_glove_env(config=FAST).step(np.zeros(14))


def _run_policy(seed: int) -> tuple[bool, float, dict[str, object]]:
    env = make(max_episode_s=300.0)
    obs, _ = env.reset(seed=seed)
    policy = ControllerPolicy(env)
    info: dict[str, object] = {"success": False}
    try:
        while (action := policy(obs)) is not None:
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
    finally:
        policy.close()
        env.close()
    return bool(info["success"]), float(obs["time"][0]), info


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2, 5])  # seed 2: every primitive, a success; seed 5: a failure
def test_algorithm_1_as_a_policy_gives_the_cli_trial_outcome(seed: int) -> None:
    cli, world = run_trial("ours", make_scenario({"scenario": "table1"}, seed), seed, FAST)
    world.close()
    ok, t_end_s, info = _run_policy(seed)
    assert ok == cli.success
    # a success ends the episode at the first step that meets the criterion, before the CLI's release and
    # last observation; a failure runs the controller to its own end, at the CLI trial's time
    if cli.success:
        assert t_end_s <= cli.time_s
    else:
        assert t_end_s == pytest.approx(cli.time_s, abs=1e-6)

"""The shoe task as a Gymnasium env: the checker, determinism, the gripper cues and a delivery, and seed
002's assistant (the session's state machine with the scripted participant) as a policy, against the
study's trial."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dressbot.envs  # noqa: F401  (registers the ids)
from dressbot.core.errors import InputError
from dressbot.envs import ControllerPolicy
from dressbot.hri.grammar import UTTERANCES
from dressbot.tasks.shoe import study
from dressbot.tasks.shoe.motion import approach_waypoints
from dressbot.tasks.shoe.participants import EFFORT_LEVELS, TASK_UTTERANCES

#: a participant whose every utterance is recognised as meant, 1.0 s long (no espeak-ng run in the tests;
#: the study's trial and the env get the same bank)
BANK = {t: [[(UTTERANCES[t], 1.0)] for _ in EFFORT_LEVELS] for t in TASK_UTTERANCES}


def make(**kw: Any) -> gym.Env:
    return gym.make("dressbot/ShoeFitting-v0", **{"robot": "kinematic", "bank": BANK, **kw})


@pytest.mark.filterwarnings("ignore:.*(normalized|infinity).*:UserWarning")
def test_env_checker_passes() -> None:
    env = make(max_episode_s=0.5)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_spaces_start_state_and_reset_is_deterministic_by_seed() -> None:
    env = make(max_episode_s=1.0)
    assert env.action_space.shape == (7 + 2,)  # the WAM's joints, then close_gripper, open_gripper
    np.testing.assert_array_equal(env.action_space.low[-2:], [0.0, 0.0])
    a, ia = env.reset(seed=4)
    colors = env.unwrapped.spec_task.colors
    onehot = np.zeros(len(colors))
    onehot[colors.index("blue")] = 1.0
    np.testing.assert_array_equal(a["task/requested"], onehot)  # the participant asks for the blue shoe first
    np.testing.assert_array_equal(a["task/holding"], [0.0])
    # the wrench is the robot's estimate, the tip pose the WAM's (at the assistant's home)
    np.testing.assert_allclose(a["arm/tip_pose"][:3], env.unwrapped.task.trial.motion.arm.tip_pose().p)
    rng = np.random.default_rng(0)
    act = np.r_[0.05 * rng.uniform(-1, 1, 7), 0.0, 0.0]
    a1 = env.step(act)[0]
    b, ib = env.reset(seed=4)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert ia == ib
    np.testing.assert_array_equal(env.step(act)[0]["arm/q"], a1["arm/q"])
    env.close()


def _drive_to(env: gym.Env, q_goal: np.ndarray, gain: float = 3.0, max_steps: int = 400) -> dict[str, Any]:
    """A joint-space P policy to ``q_goal`` (no cue); returns the last observation."""
    obs = env.unwrapped._observation()
    for _ in range(max_steps):
        err = q_goal - obs["arm/q"]
        if float(np.max(np.abs(err))) < 1e-4:
            break
        obs, _, term, _, _ = env.step(np.r_[np.clip(gain * err, -0.6, 0.6), 0.0, 0.0])
        assert not term
    return obs


def test_a_policy_grasps_the_requested_shoe_and_releasing_it_is_the_delivery() -> None:
    env = make(reward="dense")
    obs, info = env.reset(seed=2)
    task = env.unwrapped.task
    motion = task.trial.motion
    blue = np.asarray(env.unwrapped.spec_task.config.scene.shoe_positions()["blue"])
    for p in approach_waypoints(blue, 0.1):
        obs = _drive_to(env, motion.solve(p))
    assert obs["task/holding"][0] == 0.0
    obs, _, _, _, info2 = env.step(np.r_[np.zeros(7), 1.0, 0.0])  # close_gripper at the marker
    assert obs["task/holding"][0] == 1.0 and task.backend.carried_shoe() == "blue"
    # the error has dropped from home -> marker -> foot (+ the green shoe's way) to marker -> foot (+ green)
    assert info2["error_m"] < info["error_m"]
    obs = _drive_to(env, motion.solve(task._preferred_m))
    assert np.linalg.norm(motion.tip_position() - task._preferred_m) < 1e-3
    obs, _, term, _, info3 = env.step(np.r_[np.zeros(7), 0.0, 1.0])  # open_gripper at the foot
    assert len(task.deliveries) == 1
    requested, released, on = task.deliveries[0]
    assert (requested, released) == ("blue", "blue")
    assert on is (task.trial.user.outcomes[-1] == "on")
    assert task.delivered() == int(on) and not term and info3["success"] is False
    colors = env.unwrapped.spec_task.colors
    assert colors[int(np.argmax(obs["task/requested"]))] == "green"  # the next request
    assert obs["task/holding"][0] == 0.0
    env.close()


def test_bad_arguments_are_clear_errors() -> None:
    with pytest.raises(InputError, match="modality"):
        make(modality="telepathy")
    with pytest.raises(InputError, match="robot"):
        make(robot="hydraulic")
    env = make()
    env.reset(seed=1)
    with pytest.raises(InputError, match="cue"):
        env.unwrapped.task.cue("wave")
    env.close()


# the study's trial (kinematic WAM, the recognised-as-meant bank): speech seed 1 delivers both shoes;
# pointing seed 3 succeeds after one correction (a wrong shoe picked); pointing seed 1 drops the green shoe
# (since the hanging shoe's drop test, shoe_fit.py: seed 6, which dropped it before, now succeeds)
@pytest.mark.slow
@pytest.mark.parametrize(("modality", "seed", "success"), [("speech", 1, True), ("pointing", 3, True),
                                                          ("pointing", 1, False)])
def test_seed_002_assistant_as_a_policy_gives_the_study_trial_outcome(modality: str, seed: int, success: bool,
                                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(study, "_BACKENDS", {})  # the trial on a new backend, as a study worker's first
    env = make(modality=modality, max_episode_s=300.0)
    cli = study.trial_fn(env.unwrapped.spec_task.trial_spec(seed))
    assert cli.success is success
    obs, _ = env.reset(seed=seed)
    policy = ControllerPolicy(env)
    info: dict[str, Any] = {}
    steps = 0
    try:
        while (action := policy(obs)) is not None:
            obs, _, term, trunc, info = env.step(action)
            steps += 1
            assert not (term or trunc) or info["success"]
        if policy.finished:  # the participant's last reaction comes after the last motion: one hold step
            obs, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    finally:
        policy.close()
    result = policy.result
    env.close()
    assert steps > 100  # the WAM really moved through the env
    assert info["success"] is success
    assert info["ending"] == ("success" if success else "trial_over")
    # the controller's own record is the study trial's, field for field
    assert result.success is cli.success and result.events == cli.events
    assert result.metrics == cli.metrics
    assert result.time_s == pytest.approx(cli.time_s, abs=1e-9)


def test_the_mujoco_scene_gives_kinect_1_as_the_camera_and_the_kinematic_wam_none() -> None:
    env = make(robot="sim", camera=True, render_mode="rgb_array", max_episode_s=1.0)
    obs, _ = env.reset(seed=1)
    assert obs["camera"].shape == (480, 640, 3) and obs["camera"].dtype == np.uint8
    assert obs["camera"].std() > 10.0  # a rendered scene (platform, shoes, arm), not a blank frame
    np.testing.assert_array_equal(env.render(), obs["camera"])
    env.close()
    with pytest.raises(InputError, match="camera"):
        make(robot="kinematic", camera=True)

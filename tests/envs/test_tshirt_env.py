"""The T-shirt task as a Gymnasium env: the checker, determinism, the success criterion, and seed 001's
controller (DMP plan + failure detector) as a policy, against the CLI trial."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dressbot.envs  # noqa: F401  (registers the ids)
from dressbot.core.errors import InputError
from dressbot.envs import ControllerPolicy
from dressbot.tasks.tshirt.execution import ControllerRun, run_trial
from dressbot.tasks.tshirt.system import TShirtScenario

#: the fast backend: the kinematic Baxter (the same scene, sensor model and safety limits)
ROBOT = "kinematic"


def make(**kw: Any) -> gym.Env:
    return gym.make("dressbot/TShirtDressing-v0", robot=ROBOT, **kw)


@pytest.mark.filterwarnings("ignore:.*(normalized|infinity).*:UserWarning")
def test_env_checker_passes() -> None:
    env = make(max_episode_s=1.0)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_reset_is_deterministic_by_seed() -> None:
    env = make(max_episode_s=1.0)
    a, _ = env.reset(seed=3)
    for _ in range(5):
        a1, *_ = env.step(np.full(env.action_space.shape, 0.05))
    b, _ = env.reset(seed=3)
    for _ in range(5):
        b1, *_ = env.step(np.full(env.action_space.shape, 0.05))
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
        np.testing.assert_array_equal(a1[k], b1[k])
    # the garment draw (and the posture jitter) depend on the seed
    env.reset(seed=3)
    g3 = env.unwrapped.task.trial.garment.armholes["left"].params
    env.reset(seed=4)
    assert env.unwrapped.task.trial.garment.armholes["left"].params != g3
    env.close()


def test_the_episode_starts_holding_the_shirt_with_the_whole_depth_to_go() -> None:
    env = make(reward="dense")
    obs, info = env.reset(seed=0)
    task = env.unwrapped.task
    assert all(task.trial.garment.holds(a) for a in ("left", "right"))
    # nothing is on the arm yet: the error is both arms' whole required depth (hand + forearm + half the
    # upper arm, ~0.5 m each)
    assert 0.8 < info["error_m"] < 1.4
    # the wrench in the observation is the robot's estimate, not the garment's true force
    assert np.array_equal(obs["left/wrench"], env.unwrapped.robot.arm("left").estimated_wrench())
    _, r, term, _, info = env.step(np.zeros(env.action_space.shape))
    assert not term and r == pytest.approx(0.0, abs=1e-9)
    env.close()


def test_camera_observation_is_the_kinect_image() -> None:
    env = make(camera=True, max_episode_s=0.1)
    obs, _ = env.reset(seed=0)
    assert obs["camera"].shape == (424, 512, 3) and obs["camera"].dtype == np.uint8
    assert obs["camera"].std() > 5.0  # a rendered scene, not a blank image
    env.close()


def test_bad_arguments_are_clear_errors() -> None:
    with pytest.raises(InputError, match="robot"):
        gym.make("dressbot/TShirtDressing-v0", robot="ros")


def _run_policy(seed: int, **kw: Any) -> tuple[dict[str, Any], float, ControllerRun]:
    env = make(max_episode_s=60.0, **kw)
    obs, _ = env.reset(seed=seed)
    policy = ControllerPolicy(env)
    info: dict[str, Any] = {"success": False}
    try:
        while (action := policy(obs)) is not None:
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
    finally:
        policy.close()
        run = env.unwrapped.task.run
        env.close()
    return info, float(obs["time"][0]), run


# 0 deg seed 1: both arms dressed; +25 deg seed 1: both armholes catch on the fingers, the detector fires at
# 2.56 s of the clothing part and the arms back off (kinematic). Until the fifth session (2026-12-22) the failing
# case was -20 deg seed 1 (caught, detected at 2.64 s); with the gripper taught pitched 5 deg down both rings now
# miss the lowered hands there (no force to detect), so the catch case moved to the raised side.
@pytest.mark.slow
@pytest.mark.parametrize(("inclination", "seed", "success", "detected_s"),
                         [(0.0, 1, True, None), (25.0, 1, False, 2.56)])
def test_seed_001_controller_as_a_policy_gives_the_cli_trial_outcome(
        inclination: float, seed: int, success: bool, detected_s: float | None) -> None:
    sc = TShirtScenario(inclination_deg=inclination, detector_threshold_n=20.0)
    cli = run_trial(sc, seed, None, ROBOT)
    assert cli.success is success  # the CLI outcome is the one before the split into set-up/controller/evaluation
    if detected_s is None:
        assert cli.detected_s is None
    else:
        assert cli.detected_s == pytest.approx(detected_s, abs=1e-6)
    info, t_end_s, run = _run_policy(seed, inclination_deg=inclination)
    assert info["success"] is cli.success
    dt = 1.0 / sc.rate_hz
    cli_end_s = cli.t_s[-1] + sc.reach_s + dt  # the CLI trial's end: its last sample and one period
    if cli.success:  # the episode ends at the first step that meets the criterion, before the plan's end
        assert info["ending"] == "success" and sc.reach_s < t_end_s <= cli_end_s + 1e-6
    else:  # the controller detects at the CLI's time, backs off and returns at the CLI trial's end
        assert run.detected_at_s is not None and cli.detected_s is not None
        assert run.detected_at_s - run.clothing_start_s == pytest.approx(cli.detected_s, abs=1e-9)
        assert run.clothing_start_s == sc.reach_s
        assert t_end_s == pytest.approx(cli_end_s, abs=1e-6)


def test_the_controller_renders_in_its_thread_and_the_env_in_its_own() -> None:
    """The controller's perception renders the Kinect in the policy's thread, the camera observation in
    the env's: the GL context is handed over at every step (an EGL context is current in one thread)."""
    env = make(camera=True, max_episode_s=0.3)
    obs, _ = env.reset(seed=0)
    policy = ControllerPolicy(env)
    try:
        for _ in range(40):  # truncated after 30 steps (0.3 s at 100 Hz)
            action = policy(obs)
            assert action is not None
            obs, _, term, trunc, _ = env.step(action)
            assert not term
            if trunc:
                break
        assert trunc and obs["camera"].std() > 5.0
        assert env.unwrapped.task.trial.setup.robot.arm("left").qd().any()  # the controller moved the arm
    finally:
        policy.close()
        env.close()

"""Speed of the Gymnasium environments: env steps/s under a random policy, against the same robot stepped
directly in the same process (the reference), for every registered env; and the glove's controller policy
against the task's own run.

Run on demand: ``.venv/bin/python benchmarks/bench_envs.py [--robot sim|kinematic] [--steps N]
[--env glove tshirt shoe jacket]``. Prints absolute numbers and ratios to the reference measured in the same
run, so results compare across machines.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

import dressbot.envs  # noqa: F401
from dressbot.envs import ControllerPolicy
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.trial import make_scenario, run_trial

#: a random policy at 5 % of the velocity limits, so that it does not run into the joint limits at once
SCALE = 0.05


def env_kwargs(name: str, robot: str) -> dict[str, Any]:
    """``gymnasium.make`` arguments of each env on ``robot`` (the fast configurations of the tests)."""
    if name == "glove":
        return {"config": replace(GloveTaskConfig(), robot_backend=robot, perception="ground_truth")}
    if name in ("tshirt", "shoe"):  # shoe: the default participant (their bank is built before the timing)
        return {"robot": robot}
    return {"robot": robot, "mode": "naive"}


ENV_IDS = {"glove": "dressbot/GloveDressing-v0", "tshirt": "dressbot/TShirtDressing-v0",
           "shoe": "dressbot/ShoeFitting-v0", "jacket": "dressbot/JacketDressing-v0"}


def bench_random(name: str, robot: str, steps: int, seed: int) -> None:
    """Random-policy env steps/s of one env, and the same robot's bare loop (zero commands and one control
    period through the protocol, no observation, no evaluation) in the same process."""
    env = gym.make(ENV_IDS[name], max_episode_s=1e6, **env_kwargs(name, robot))
    env.reset(seed=seed)
    env.action_space.seed(seed)
    base = env.unwrapped
    robot_ = base.robot
    t = time.perf_counter()
    for _ in range(steps):
        for arm_name in base.task.arm_names:
            arm = robot_.arm(arm_name)
            arm.command_joint_velocities(np.zeros(len(arm.joint_names)))
        robot_.step()
    ref_s = (time.perf_counter() - t) / steps
    env.reset(seed=seed)
    n_cue = len(base.cues)
    t = time.perf_counter()
    n = resets = 0
    while n < steps:
        a = SCALE * env.action_space.sample()
        if n_cue:
            a[-n_cue:] = 0.0  # no cue: the user holds still, the gripper stays (a cue is one event)
        _, _, term, trunc, _ = env.step(a)
        n += 1
        if term or trunc:
            env.reset(seed=seed)
            resets += 1
    env_s = (time.perf_counter() - t) / n
    env.close()
    print(f"{name} ({robot}): random policy {1.0 / env_s:,.0f} env steps/s ({resets} resets); direct robot loop "
          f"{1.0 / ref_s:,.0f} steps/s; env/direct time per step = {env_s / ref_s:.2f}", flush=True)


def bench_glove_policy(robot: str, seed: int) -> None:
    """Algorithm 1 as a policy against its own run (wall time per simulated second)."""
    cfg = env_kwargs("glove", robot)["config"]
    env = gym.make(ENV_IDS["glove"], config=cfg, max_episode_s=1e6)
    t = time.perf_counter()
    cli, world = run_trial("ours", make_scenario({"scenario": "table1"}, seed), seed, cfg)
    world.close()
    cli_s = time.perf_counter() - t
    obs, _ = env.reset(seed=seed)
    policy = ControllerPolicy(env)
    t = time.perf_counter()
    steps = 0
    while (a := policy(obs)) is not None:
        obs, _, term, trunc, info = env.step(a)
        steps += 1
        if term or trunc:
            break
    pol_s = time.perf_counter() - t
    policy.close()
    env.close()
    print(f"Algorithm 1 as a policy, seed {seed}: {steps} steps, {steps / pol_s:,.0f} steps/s, "
          f"{obs['time'][0] / pol_s:.1f}x real time; the CLI trial {cli.time_s / cli_s:.1f}x real time; "
          f"policy/CLI wall time per simulated second = {(pol_s / obs['time'][0]) / (cli_s / cli.time_s):.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", choices=("sim", "kinematic"), default="sim")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--env", nargs="+", choices=tuple(ENV_IDS), default=list(ENV_IDS))
    ap.add_argument("--no-policy", action="store_true", help="skip the glove controller-policy comparison")
    args = ap.parse_args()
    for name in args.env:
        bench_random(name, args.robot, args.steps, args.seed)
    if "glove" in args.env and not args.no_policy:
        bench_glove_policy(args.robot, args.seed)


if __name__ == "__main__":
    main()

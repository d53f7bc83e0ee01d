"""Speed of the Gymnasium environments: env steps/s under a random policy, against the same robot stepped
directly in the same process (the reference), and the controller policy against the task's own run.

Run on demand: ``.venv/bin/python benchmarks/bench_envs.py [--robot sim|kinematic] [--steps N]``. Prints
absolute numbers and ratios to the reference measured in the same run, so results compare across machines.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np

import dressbot.envs  # noqa: F401
from dressbot.envs import ControllerPolicy
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.trial import make_scenario, run_trial


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", choices=("sim", "kinematic"), default="sim")
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2)
    args = ap.parse_args()
    cfg = replace(GloveTaskConfig(), robot_backend=args.robot, perception="ground_truth")
    env = gym.make("dressbot/GloveDressing-v0", config=cfg, max_episode_s=1e6)
    env.reset(seed=args.seed)
    env.action_space.seed(args.seed)
    robot = env.unwrapped.robot
    # reference: the same robot, zero commands through the protocol and one control period, no env
    t = time.perf_counter()
    for _ in range(args.steps):
        for name in env.unwrapped.task.arm_names:
            arm = robot.arm(name)
            arm.command_joint_velocities(np.zeros(len(arm.joint_names)))
        robot.step()
    ref_s = (time.perf_counter() - t) / args.steps
    env.reset(seed=args.seed)
    scale = 0.05  # 5 % of the velocity limits: a random policy that does not run into the joint limits
    t = time.perf_counter()
    n = 0
    while n < args.steps:
        _, _, term, trunc, _ = env.step(scale * env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset(seed=args.seed)
    env_s = (time.perf_counter() - t) / n
    print(f"glove ({args.robot}): random policy {1.0 / env_s:,.0f} env steps/s; direct robot loop "
          f"{1.0 / ref_s:,.0f} steps/s; env/direct time per step = {env_s / ref_s:.2f}")
    t = time.perf_counter()
    cli, world = run_trial("ours", make_scenario({"scenario": "table1"}, args.seed), args.seed, cfg)
    world.close()
    cli_s = time.perf_counter() - t
    obs, _ = env.reset(seed=args.seed)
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
    print(f"Algorithm 1 as a policy, seed {args.seed}: {steps} steps, {steps / pol_s:,.0f} steps/s, "
          f"{obs['time'][0] / pol_s:.1f}x real time; the CLI trial {cli.time_s / cli_s:.1f}x real time; "
          f"policy/CLI wall time per simulated second = {(pol_s / obs['time'][0]) / (cli_s / cli.time_s):.2f}")


if __name__ == "__main__":
    main()

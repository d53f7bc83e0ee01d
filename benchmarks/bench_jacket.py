"""Speed of the seed-003 pipeline against the issue's targets (run on demand, not a test).

    nice -n 10 .venv/bin/python benchmarks/bench_jacket.py [--forest-images 3000] [--forest-depth 20]
    nice -n 10 .venv/bin/python benchmarks/bench_jacket.py --part robot   # the robot side only (no forest)

Absolute times plus ratios to references measured in the same run:

- pose estimate of one 640x480 frame (foreground, forest on every foreground pixel, joints); target
  <= 100 ms on one core (the camera runs at 30 Hz: 33 ms); reference: one MuJoCo depth render of the
  same 640x480 view;
- Figueiredo-Jain fit on 3000 3-D samples; target <= 1 s; reference: scikit-learn GaussianMixture with
  K fixed to the answer (full covariances, same samples);
- training one forest (default 300 images, depth 20; the issue's target is 3000 images, depth 20,
  <= 15 min: pass --forest-images 3000);
- one training frame from the analytic renderer vs one MuJoCo render of the same capsule body;
- the robot side (``--part robot`` alone): the protocol's control step per arm of the jacket's moves
  (target <= 50 us of overhead) on both backends, measured two ways: (1) one arm's state read and
  safety-filtered velocity command plus its half of the move watch (estimated wrenches, 1 in 5 periods
  the arm distance); (2) whole ``move_joints`` periods (adds the min-jerk reference) with the physics
  taken out (``step()`` only counts), per arm; reference: one bare ``mujoco.mj_step`` of the jacket scene
  (a control period is 10 of them) and one ``robot.step()``. And one whole trial (naive placement, true
  labels: no forest) per backend against its simulated time (real-time factor).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable

import numpy as np


def _best(fn: Callable[[], object], n: int = 5) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts)


def _median_of(fn: Callable[[], object], n: int) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


class _NoPhysics:
    """A robot whose ``step()`` only counts control periods (everything else is the wrapped robot's)."""

    def __init__(self, robot: object) -> None:
        self._robot = robot
        self.periods = 0

    def __getattr__(self, name: str) -> object:
        return getattr(self._robot, name)

    def step(self) -> None:
        self.periods += 1


def _bench_backend(backend: str, res: dict[str, float]) -> None:
    """Protocol control step per arm, (1) directly and (2) as move period minus bare step, on ``backend``."""
    import mujoco

    from dressbot.garments.jacket import JacketGarment, JacketParams
    from dressbot.sim.arm_geometry import ArmLinkDistance
    from dressbot.sim.motion import move_joints
    from dressbot.tasks.jacket.execute import MoveWatch
    from dressbot.tasks.jacket.scene import START_Q, build_scene, set_up_arms
    from dressbot.tasks.jacket.topview import TopViewCameraConfig, topview_user
    from dressbot.tasks.jacket.trial import ARM_DISTANCE_FIRST_LINK
    from dressbot.tasks.jacket.user import SimulatedUser

    body = topview_user()
    scene = build_scene(backend, body, TopViewCameraConfig(), 0, 0.02, 15.0)
    robot = scene.robot
    set_up_arms(robot)
    user = SimulatedUser(body, body.neutral_q(), robot.base_pose(), robot.sim)
    robot.sim.add_garment(JacketGarment(JacketParams(), user))
    watch = MoveWatch(robot, ArmLinkDistance("baxter", first_link=ARM_DISTANCE_FIRST_LINK))
    arm = robot.arm("left")
    qd = np.full(7, 0.01)

    def control_step() -> None:
        watch()  # the move's watch (both arms' wrench; 1 in 5: the arm distance), per period
        arm.q()
        arm.command_joint_velocities(qd)

    for _ in range(200):
        control_step()
    # one period of the watch covers both arms: charge half of it to this arm
    t_watch = _median_of(watch, 3000)
    t_step = _median_of(control_step, 3000)
    res[f"{backend}_control_step_per_arm_us"] = 1e6 * (t_step - t_watch / 2)
    # (2) whole move_joints periods (min-jerk reference, state reads, safety-filtered commands, the watch)
    # with the physics taken out: the same robot behind a step() that only counts periods
    goal = {n: np.asarray(START_Q[n]) + 0.05 for n in ("left", "right")}
    frozen = _NoPhysics(robot)
    per_period = []
    for _ in range(7):
        frozen.periods = 0
        t = time.perf_counter()
        move_joints(frozen, goal, duration_s=1.0, should_stop=watch)
        per_period.append((time.perf_counter() - t) / frozen.periods)
    res[f"{backend}_move_period_without_physics_per_arm_us"] = 1e6 * float(np.median(per_period)) / 2
    t = time.perf_counter()
    for _ in range(200):
        robot.step()
    res[f"{backend}_step_ms"] = 1e3 * (time.perf_counter() - t) / 200
    if backend == "sim":
        model = robot.sim.world.model
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data)
        res["reference_bare_mj_step_us"] = 1e6 * _median_of(lambda: mujoco.mj_step(model, data), 3000)
    robot.close()


def bench_robot(res: dict[str, float]) -> None:
    """The jacket's robot side on both backends: protocol control step per arm, whole trial."""
    from dressbot.tasks.jacket.trial import TrialConfig, run_trial

    for backend in ("sim", "kinematic"):
        _bench_backend(backend, res)
    for backend in ("sim", "kinematic"):
        t = time.perf_counter()
        tr = run_trial(3, TrialConfig(mode="naive", right_limitation=0.0, oracle_labels=True, robot=backend),
                       None, None, None)
        wall = time.perf_counter() - t
        res[f"{backend}_trial_wall_s"] = wall
        res[f"{backend}_trial_simulated_s"] = float(tr.metrics["simulated_time_s"])
        res[f"{backend}_trial_real_time_factor"] = float(tr.metrics["simulated_time_s"]) / wall
        res[f"{backend}_trial_last_step"] = float(tr.metrics.get("last_step", 0))
    for backend in ("sim", "kinematic"):
        for key in ("control_step_per_arm_us", "move_period_without_physics_per_arm_us"):
            res[f"ratio_{backend}_{key.removesuffix('_us')}_to_bare_mj_step"] = (
                res[f"{backend}_{key}"] / res["reference_bare_mj_step_us"])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--forest-images", type=int, default=300)
    ap.add_argument("--forest-depth", type=int, default=20)
    ap.add_argument("--part", choices=("all", "perception", "robot"), default="all")
    args = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    res: dict[str, float] = {}
    if args.part in ("all", "robot"):
        bench_robot(res)
    if args.part in ("all", "perception"):
        bench_perception(args, res)
    res["load_average_1min"] = os.getloadavg()[0]
    print(json.dumps(res, indent=2))


def bench_perception(args: argparse.Namespace, res: dict[str, float]) -> None:
    """Forest training, pose estimate, Figueiredo-Jain fit, analytic vs MuJoCo render."""
    import mujoco
    from sklearn.mixture import GaussianMixture

    from dressbot.perception.body_parts import ColourLabeller, UpperBodyPoseEstimator
    from dressbot.perception.forest import ForestConfig, RandomisedForest
    from dressbot.perception.part_labels import N_PARTS
    from dressbot.tasks.jacket.dataset import DatasetConfig, generate_frames
    from dressbot.tasks.jacket.motions import motion_poses
    from dressbot.tasks.jacket.table2 import Table2Config, build_training_set, calibrate_head
    from dressbot.tasks.jacket.topview import (
        TopViewCameraConfig,
        TopViewRenderer,
        body_geometry,
        geometry_mjcf,
        topview_user,
    )
    from dressbot.usermodel import FigueiredoJainGMM

    cam = TopViewCameraConfig()
    head = calibrate_head(cam, "male_50th")
    # forest training
    t = time.perf_counter()
    stack, samples = build_training_set(args.forest_images, Table2Config(), cam, head, ColourLabeller())
    res["training_frames_s"] = time.perf_counter() - t
    t = time.perf_counter()
    forest = RandomisedForest(ForestConfig(max_depth=args.forest_depth), random_state=0).fit(stack, samples,
                                                                                            N_PARTS)
    res["forest_train_s"] = time.perf_counter() - t
    res["forest_train_images"] = args.forest_images
    res["forest_train_depth"] = args.forest_depth
    # pose estimate per frame vs a MuJoCo render
    frames = [f for f, _ in generate_frames(DatasetConfig(n_frames=5, motion="D", body_sizes=("male_50th",), seed=9))]
    est = UpperBodyPoseEstimator(forest, cam.K(), cam.T_robot_camera(), head)
    est.estimate(frames[0].depth_m)
    k = iter(range(10**6))
    res["pose_estimate_ms"] = 1000 * _best(lambda: est.estimate(frames[next(k) % 5].depth_m), 10)
    body = topview_user()
    caps = body_geometry(body, motion_poses("D", 1, body, np.random.default_rng(0)))
    model = mujoco.MjModel.from_xml_string(geometry_mjcf(caps, 0, cam))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    r = mujoco.Renderer(model, cam.height, cam.width)
    r.enable_depth_rendering()

    def render() -> None:
        r.update_scene(data, camera="top")
        r.render()

    render()
    res["mujoco_depth_render_ms"] = 1000 * _best(render, 10)
    ours = TopViewRenderer(cam)
    rng = np.random.default_rng(0)
    ours.render(caps, 0, rng)
    res["analytic_rgbd_render_ms"] = 1000 * _best(lambda: ours.render(caps, 0, rng), 10)
    r.close()
    # Figueiredo-Jain on 3000 3-D samples
    g = np.random.default_rng(1)
    means = np.array([[0.6, -0.4, 0.1], [0.7, -0.2, 0.2], [0.5, -0.5, 0.3]])
    X = np.concatenate([g.normal(m, 0.03, (1000, 3)) for m in means])
    FigueiredoJainGMM(random_state=0).fit(X[:300])
    res["fj_fit_3000x3_s"] = _best(lambda: FigueiredoJainGMM(k_max=10, random_state=0).fit(X), 3)
    res["sklearn_gmm_k3_s"] = _best(lambda: GaussianMixture(3, random_state=0).fit(X), 3)
    res["ratio_pose_estimate_to_mujoco_render"] = res["pose_estimate_ms"] / res["mujoco_depth_render_ms"]
    res["ratio_analytic_to_mujoco_render"] = res["analytic_rgbd_render_ms"] / res["mujoco_depth_render_ms"]
    res["ratio_fj_to_sklearn_fixed_k"] = res["fj_fit_3000x3_s"] / res["sklearn_gmm_k3_s"]


if __name__ == "__main__":
    main()

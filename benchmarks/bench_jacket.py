"""Speed of the seed-003 pipeline against the issue's targets (run on demand, not a test).

    nice -n 10 .venv/bin/python benchmarks/bench_jacket.py [--forest-images 3000] [--forest-depth 20]

Absolute times plus ratios to references measured in the same run:

- pose estimate of one 640x480 frame (foreground, forest on every foreground pixel, joints); target
  <= 100 ms on one core (the camera runs at 30 Hz: 33 ms); reference: one MuJoCo depth render of the
  same 640x480 view;
- Figueiredo-Jain fit on 3000 3-D samples; target <= 1 s; reference: scikit-learn GaussianMixture with
  K fixed to the answer (full covariances, same samples);
- training one forest (default 300 images, depth 20; the issue's target is 3000 images, depth 20,
  <= 15 min: pass --forest-images 3000);
- one training frame from the analytic renderer vs one MuJoCo render of the same capsule body.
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--forest-images", type=int, default=300)
    ap.add_argument("--forest-depth", type=int, default=20)
    args = ap.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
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

    res: dict[str, float] = {}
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
    res["load_average_1min"] = os.getloadavg()[0]
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()

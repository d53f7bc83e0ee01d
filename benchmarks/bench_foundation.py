"""Foundation benchmarks (on demand): control step, simulation rate, rendering rate.

Each number is printed absolute and as a ratio to a reference measured in the same process, because
these machines are noisy:

* control step per arm (state read, Jacobian, damped pseudo-inverse, safety-filtered command) — target
  median <= 50 us; reference: one bare ``mj_jacSite`` call on the same model;
* Baxter + mannequin simulation — target >= 20,000 steps/s on one core; reference: the same model
  stepped by ``mujoco.mj_step`` alone (the ratio is dressbot's overhead);
* 640x480 rendering — targets depth >= 60 fps, RGB >= 30 fps; reference: the same renderer on an
  empty scene.

Run: ``.venv/bin/python benchmarks/bench_foundation.py``
"""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from dressbot.control import ResolvedRateController  # noqa: E402
from dressbot.sim import CameraSpec, SceneBuilder, look_at, rotation_tuple  # noqa: E402


def _person_xml() -> str:
    try:
        from dressbot.humans import Mannequin  # type: ignore[attr-defined]

        return str(Mannequin().mjcf())
    except Exception:
        from dressbot.humans import Hand

        return Hand().mjcf()


def _world():
    b = SceneBuilder()
    b.add_robot("baxter", pos=(0.0, 0.0, 0.93))
    b.add_body_xml(_person_xml())
    eye = (1.9, 0.0, 1.6)
    b.add_camera(CameraSpec("cam", pos=eye, R_parent_optical=rotation_tuple(look_at(eye, (0.5, 0.0, 1.0)))))
    return b.build(seed=0)


def _timeit(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def bench_control_step() -> None:
    w = _world()
    arm = w.arm("left")
    arm.set_q((-0.3, -0.6, -0.4, 1.6, 0.3, 0.6, 0.0))
    p, R = arm.tip_pose()
    target = p + 0.02
    ctl = ResolvedRateController(gain_per_s=2.0)

    def step() -> None:
        w.state_version += 1  # as after a physics step: the cached Jacobian is recomputed
        arm.command_joint_velocities(ctl.command(arm, target, R))

    jacp = np.zeros((3, w.model.nv))
    jacr = np.zeros((3, w.model.nv))
    sid = w.model.site("left_gripper_tip").id

    def ref() -> None:
        mujoco.mj_jacSite(w.model, w.data, jacp, jacr, sid)

    _timeit(step, 200)
    t = statistics.median(_timeit(step, 3000)) * 1e6
    r = statistics.median(_timeit(ref, 3000)) * 1e6
    print(f"control step per arm : median {t:7.1f} us  (target <= 50 us)  ratio to bare mj_jacSite {t / r:6.1f}x")


def bench_simulation() -> None:
    w = _world()
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n // 10):
        w.step(10)  # 10 physics steps per control period (a 50 Hz loop at 2 ms)
    dressbot_rate = n / (time.perf_counter() - t0)
    d = mujoco.MjData(w.model)
    t0 = time.perf_counter()
    mujoco.mj_step(w.model, d, nstep=n)
    raw_rate = n / (time.perf_counter() - t0)
    print(f"simulation Baxter+person: {dressbot_rate:9.0f} steps/s (target >= 20000)  raw mj_step {raw_rate:9.0f} "
          f"steps/s  ratio {dressbot_rate / raw_rate:4.2f}")
    # the same with a 100 Hz resolved-rate loop on both arms and a garment force on each gripper
    ctl = ResolvedRateController(gain_per_s=2.0)
    targets = {}
    for name in ("left", "right"):
        arm = w.arm(name)
        p, R = arm.tip_pose()
        targets[name] = (p + np.array([-0.05, 0.0, 0.03]), R)
        arm.set_external_force([0.0, 0.0, 2.0])
    t0 = time.perf_counter()
    for _ in range(n // 5):
        for name, (p, R) in targets.items():
            arm = w.arm(name)
            arm.command_joint_velocities(ctl.command(arm, p, R))
        w.step(5)
    loop_rate = n / (time.perf_counter() - t0)
    print(f"  with 100 Hz control of both arms: {loop_rate:9.0f} steps/s = {loop_rate * w.timestep_s:5.1f}x real time")


def bench_render() -> None:
    w = _world()
    cam = w.camera("cam")
    empty = SceneBuilder(floor=False)
    empty.add_camera(CameraSpec("cam", pos=(0, 0, 1)))
    we = empty.build()
    ce = we.camera("cam")
    for name, fn, ref, target in (("depth", cam.depth, ce.depth, 60), ("rgb", cam.rgb, ce.rgb, 30)):
        fn()
        ref()
        t = statistics.median(_timeit(fn, 60))
        r = statistics.median(_timeit(ref, 60))
        print(f"render 640x480 {name:5s}: {1 / t:7.1f} fps (target >= {target})  empty-scene {1 / r:7.1f} fps  "
              f"ratio {r / t:4.2f}")


if __name__ == "__main__":
    bench_control_step()
    bench_simulation()
    bench_render()

"""Timings of the human models (run on demand: ``.venv/bin/python benchmarks/bench_humans.py``).

Reported as absolute numbers and as ratios to a reference measured in the same run: one 4x4 matrix
product chain in plain numpy per link (``ref``), so that numbers from different machines compare.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from dressbot.humans import Hand, Mannequin, SeatedUser, UpperBody
from dressbot.humans._tree import wrap_mujoco


def _best(fn, repeat: int = 5, number: int = 1) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(0)
    ub = UpperBody()
    n = 10_000
    Q = ub.sample_q(rng, n)

    # Reference: MuJoCo mj_kinematics of the same body, one pose at a time (what a loop over poses costs).
    model = mujoco.MjModel.from_xml_string(wrap_mujoco(ub.mjcf()))
    data = mujoco.MjData(model)
    adr = [model.joint(j).qposadr[0] for j in ub.mjcf_joint_names]
    m = 2000

    def mj_loop() -> None:
        for i in range(m):
            data.qpos[adr] = Q[i]
            mujoco.mj_kinematics(model, data)

    t_mj = _best(mj_loop, repeat=3) / m
    t_batch = _best(lambda: ub.joint_positions(Q), repeat=5) / n
    rows = iter(Q)  # a new pose per call (the last single pose is cached)
    t_single = _best(lambda: ub.joint_positions(next(rows)), repeat=5, number=200)
    print(
        f"upper body FK, batch of {n}: {t_batch * 1e6:.2f} us/pose "
        f"(ratio to MuJoCo mj_kinematics per pose {t_batch / t_mj:.2f}; mj_kinematics {t_mj * 1e6:.2f} us)"
    )
    print(f"upper body FK, single pose: {t_single * 1e6:.1f} us")
    print(f"upper body random poses x{n}: {_best(lambda: ub.sample_q(rng, n)) * 1e3:.2f} ms")
    for name, make in (
        ("hand", Hand),
        ("mannequin", Mannequin),
        ("seated user", SeatedUser),
        ("upper body", UpperBody),
    ):
        t_build = _best(lambda make=make: make(), repeat=5)
        body = make()
        t_xml = _best(lambda body=body: body.mjcf(), repeat=5)
        xml = body.mjcf()
        t_compile = _best(lambda xml=xml: mujoco.MjModel.from_xml_string(wrap_mujoco(xml)), repeat=3)
        print(
            f"{name:12s} build {t_build * 1e3:6.2f} ms  mjcf {t_xml * 1e3:6.2f} ms  compile {t_compile * 1e3:6.2f} ms"
        )
    user = SeatedUser()
    targets = rng.uniform((0.3, -0.5, 0.0), (0.8, 0.5, 0.3), (200, 3))
    t_point = _best(lambda: [user.arm_pose_pointing_at(t) for t in targets], repeat=3) / len(targets)
    print(f"seated pointing helper: {t_point * 1e6:.0f} us/call")


if __name__ == "__main__":
    main()

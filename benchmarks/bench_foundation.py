"""Foundation benchmarks (on demand): control step, simulation rate, rendering rate.

Each number is printed absolute and as a ratio to a reference measured in the same process, because
these machines are noisy:

* control step per arm (state read, Jacobian, damped pseudo-inverse, safety-filtered command) — target
  median <= 50 us; reference: one bare ``mj_jacSite`` call on the same model; measured on the world's arm
  and through the robot protocol on both backends (``MujocoRobot``, ``KinematicRobot``, whose Jacobian is
  recomputed from its kinematic model after every integration);
* ``core.transforms.rotation_error`` (every control step; plain numpy) against pytransform3d's
  ``compact_axis_angle_from_matrix(check=False)`` on the same matrices (the reason it stays numpy);
* Baxter + mannequin simulation — target >= 20,000 steps/s on one core; reference: the same model
  stepped by ``mujoco.mj_step`` alone (the ratio is dressbot's overhead);
* the cost of contacts: physics steps/s of the glove world (Baxter, the seed 000 hand, the glove's proxy
  geoms) with the hand's collision geometry on, against the same compiled world with the person's
  collision bits cleared, alternating in the same process; once with the grippers at their start pose (no
  contact: broad- and narrow-phase only) and once with the left gripper pressed into the hand's palm
  (contacts in the constraint solver);
* 640x480 rendering — targets depth >= 60 fps, RGB >= 30 fps; reference: ``mujoco.Renderer`` on an
  empty scene (also shown: ``mujoco.Renderer`` on the same scene, i.e. what MuJoCo + Mesa cost without
  dressbot's renderer); ``rgbd`` renders both images of one state.

Run: ``.venv/bin/python benchmarks/bench_foundation.py`` (``--render`` for the rendering part only,
``--contacts`` for the contact cost only)
"""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from dressbot.control import ResolvedRateController  # noqa: E402
from dressbot.sim import CameraSpec, KinematicRobot, MujocoRobot, SceneBuilder, look_at, rotation_tuple  # noqa: E402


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


def bench_protocol_step() -> None:
    """The same control step through the robot protocol on each backend (per arm)."""
    q = (-0.3, -0.6, -0.4, 1.6, 0.3, 0.6, 0.0)
    ctl = ResolvedRateController(gain_per_s=2.0)
    w = _world()
    jacp = np.zeros((3, w.model.nv))
    jacr = np.zeros((3, w.model.nv))
    sid = w.model.site("left_gripper_tip").id

    def ref() -> None:
        mujoco.mj_jacSite(w.model, w.data, jacp, jacr, sid)

    r = statistics.median(_timeit(ref, 3000)) * 1e6
    robots = {"MujocoRobot": MujocoRobot(w), "KinematicRobot": KinematicRobot("baxter", base_pos=(0.0, 0.0, 0.93))}
    for label, robot in robots.items():
        robot.sim.teleport("left", q)
        arm = robot.arm("left")
        p, R = arm.tip_pose()
        target = p + 0.02
        bump = (lambda w=w: setattr(w, "state_version", w.state_version + 1)) if label == "MujocoRobot" else None
        dq = np.full(7, 1e-7)

        def step(arm=arm, bump=bump, target=target, R=R, dq=dq) -> None:
            if bump is not None:
                bump()  # as after a physics step: the cached Jacobian is recomputed
            else:
                arm._q = arm._q + dq  # as after an integration: FK + Jacobian recomputed
            arm.command_joint_velocities(ctl.command(arm, target, R))

        _timeit(step, 200)
        t = statistics.median(_timeit(step, 3000)) * 1e6
        print(f"  protocol, {label:14s}: median {t:7.1f} us  (target <= 50 us)  ratio to bare mj_jacSite "
              f"{t / r:6.1f}x")


def bench_rotation_error() -> None:
    import pytransform3d.rotations as pr
    from scipy.spatial.transform import Rotation

    from dressbot.core.transforms import rotation_error

    Rc = Rotation.random(random_state=0).as_matrix()
    for angle in (0.05, 2.5):  # a tracking error, and one past pi/2 (the symmetric-part branch)
        Rd = Rotation.from_rotvec(angle * np.array([0.6, 0.0, 0.8])).as_matrix() @ Rc
        ours = statistics.median(_timeit(lambda Rd=Rd: rotation_error(Rd, Rc), 20000)) * 1e6
        lib = statistics.median(_timeit(lambda Rd=Rd: pr.compact_axis_angle_from_matrix(Rd @ Rc.T, check=False),
                                        20000)) * 1e6
        print(f"rotation_error ({angle:4.2f} rad): {ours:5.2f} us; pytransform3d {lib:5.2f} us  "
              f"ratio pytransform3d / ours {lib / ours:4.1f}x")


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


def _steps_per_s(world, n: int, person_bits: tuple, geoms) -> tuple[float, float]:
    """(raw ``mj_step`` rate, world step rate) [steps/s] from the world's current state, which is kept."""
    m = world.model
    m.geom_contype[geoms], m.geom_conaffinity[geoms] = person_bits
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, world.data)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    raw = n / (time.perf_counter() - t0)
    state = mujoco.MjData(m)
    mujoco.mj_copyData(state, m, world.data)
    t0 = time.perf_counter()
    for _ in range(n // 10):
        world.step(10)
    stepped = n / (time.perf_counter() - t0)
    mujoco.mj_copyData(world.data, m, state)  # the next run starts from the same state
    return raw, stepped


def bench_contacts(repeats: int = 5, n: int = 4000) -> None:
    """Physics steps/s of the glove world with and without the hand's collision geometry (one process)."""
    from dataclasses import replace

    from dressbot.control.safety import SafetyConfig
    from dressbot.core.collision import PERSON_CONTYPE
    from dressbot.tasks.glove.config import GloveTaskConfig
    from dressbot.tasks.glove.hand import make_hand
    from dressbot.tasks.glove.scenario import sample_table1
    from dressbot.tasks.glove.world import GloveWorld

    hand = make_hand()
    cfg = replace(GloveTaskConfig(), perception="ground_truth", robot_backend="sim")
    glove = GloveWorld(hand, sample_table1(hand, 0).model(hand), cfg, 0)
    world = glove.robot.world  # type: ignore[attr-defined]
    m = world.model
    person = np.nonzero(m.geom_contype & PERSON_CONTYPE)[0]
    on = (m.geom_contype[person].copy(), m.geom_conaffinity[person].copy())
    off = (np.zeros_like(on[0]), np.zeros_like(on[1]))
    for a in world.arms.values():
        a.safety.config = SafetyConfig(force_limit_n=None, body_region_limits=False)

    def ratio(label: str) -> None:
        rows = []
        for _ in range(repeats):  # alternate, so drifts of the machine's load hit both
            rows.append((_steps_per_s(world, n, on, person), _steps_per_s(world, n, off, person)))
        m.geom_contype[person], m.geom_conaffinity[person] = on
        for k, what in ((0, "raw mj_step"), (1, "world.step (glove model included)")):
            w_med = statistics.median(r[0][k] for r in rows)
            wo_med = statistics.median(r[1][k] for r in rows)
            ratio_med = statistics.median(r[0][k] / r[1][k] for r in rows)
            print(f"  {label}, {what}: with collisions {w_med:8.0f} steps/s, without {wo_med:8.0f} steps/s, "
                  f"with/without {ratio_med:4.2f}")

    print(f"contacts, glove world ({len(person)} person geoms):")
    ratio(f"grippers at the start pose (ncon {world.data.ncon})")
    # press the left gripper's fingers into the palm: drive it towards the palm centre until it touches
    arm = world.arm("left")
    ctl = ResolvedRateController(gain_per_s=2.0, max_linear_speed_m_s=0.1)
    palm = world.data.geom("hand_palm").xpos.copy()
    _, R = arm.tip_pose()
    for _ in range(300):
        if arm.person_contact_regions():
            break
        arm.command_joint_velocities(ctl.command(arm, palm, R))
        world.step(10)
    for _ in range(20):  # and hold on
        arm.command_joint_velocities(ctl.command(arm, palm, R))
        world.step(10)
    ratio(f"left gripper pressed on the hand (ncon {world.data.ncon}: "
          f"{', '.join(arm.person_contact_regions()) or 'no contact'})")
    glove.close()


def bench_render(repeats: int = 5, frames: int = 40) -> None:
    """640x480 camera images: ``SimCamera`` against ``mujoco.Renderer`` (empty scene, and the same scene).

    Each repeat times every variant in turn (median frame time of ``frames``); printed are the medians
    over repeats of the rate and of the ratio to the empty-scene reference of the same repeat.
    """
    w = _world()
    cam = w.camera("cam")
    empty = SceneBuilder(floor=False)
    empty.add_camera(CameraSpec("cam", pos=(0, 0, 1)))
    we = empty.build()
    r_empty = mujoco.Renderer(we.model, 480, 640)
    r_same = mujoco.Renderer(w.model, 480, 640)

    def raw(r: mujoco.Renderer, data: mujoco.MjData, depth: bool):
        def fn() -> None:
            if depth:
                r.enable_depth_rendering()
            else:
                r.disable_depth_rendering()
            r.update_scene(data, camera=0)
            r.render()
        return fn

    cases = (  # name, dressbot call, reference (empty scene), MuJoCo's renderer on the same scene, target fps
        ("depth", cam.depth, raw(r_empty, we.data, True), raw(r_same, w.data, True), 60.0),
        ("rgb", cam.rgb, raw(r_empty, we.data, False), raw(r_same, w.data, False), 30.0),
        ("rgbd", cam.rgbd, None, None, None),
    )
    fps: dict[str, list[float]] = {c[0]: [] for c in cases}
    ref_fps: dict[str, list[float]] = {c[0]: [] for c in cases}
    same_fps: dict[str, list[float]] = {c[0]: [] for c in cases}
    ratio: dict[str, list[float]] = {c[0]: [] for c in cases}
    for _ in range(repeats):
        for name, fn, ref, same, _target in cases:
            fn()
            t = statistics.median(_timeit(fn, frames))
            fps[name].append(1 / t)
            if ref is not None and same is not None:
                ref()
                same()
                r = statistics.median(_timeit(ref, frames))
                ref_fps[name].append(1 / r)
                same_fps[name].append(1 / statistics.median(_timeit(same, frames)))
                ratio[name].append(r / t)
    med = {name: statistics.median(v) for name, v in fps.items()}
    for name, _fn, _ref, _same, target in cases:
        line = f"render 640x480 {name:5s}: {med[name]:7.1f} fps"
        if target is not None:
            line += (f" (target >= {target:.0f})  empty-scene mujoco.Renderer "
                     f"{statistics.median(ref_fps[name]):7.1f} fps  ratio {statistics.median(ratio[name]):4.2f}"
                     f"  [same scene, mujoco.Renderer {statistics.median(same_fps[name]):6.1f} fps]")
        else:
            line += f" (both images; rgb then depth would be {1 / (1 / med['rgb'] + 1 / med['depth']):5.1f} fps)"
        print(line)
    r_empty.close()
    r_same.close()
    w.close()
    we.close()


if __name__ == "__main__":
    import sys

    if "--contacts" in sys.argv:
        bench_contacts()
        sys.exit(0)
    if "--render" not in sys.argv:
        bench_control_step()
        bench_protocol_step()
        bench_rotation_error()
        bench_simulation()
        bench_contacts()
    bench_render()

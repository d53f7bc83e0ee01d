"""ROS benchmarks (on demand): command-to-state round trip, and the control-loop rate over ROS vs in process.

Set-up: a master on a free loopback port, ``dressbot ros serve --robot R`` in a child process, and a
:class:`~dressbot.ros.baxter.RosBaxter` / :class:`~dressbot.ros.wam.RosWam` client in this process, next
to an in-process :class:`~dressbot.sim.robot.MujocoRobot` of the same scene as the reference.

* **Round trip**: the arm at rest is commanded a 0.3 rad/s step on joint 1; the time until a joint
  state showing >= 10 % of it arrives, on the simulated clock (ROS time) and on the wall clock. The same
  measured in process on the simulated clock is the arm's own response: the difference is what ROS adds.
  For Baxter also the gripper command acknowledgement (``command_sequence`` echo): transport + one tick.
* **Loop rate**: a resolved-rate loop (seed 000 eq. (1): read the state, tip pose and Jacobian, damped
  pseudo-inverse, safety-filtered command, step) tracking a circle. In process it runs as fast as the CPU
  allows (steps per wall second, and as a multiple of real time); over ROS it runs against the robot's
  100 Hz clock: the rate reached, the ticks missed, and the CPU time of one step's work without the wait.

* **A task's loop** (``--task glove``): the glove trial of ``--glove-seed`` (ground-truth perception,
  Algorithm 1) in process on the MuJoCo Baxter and over ROS against ``dressbot ros serve --scenario
  glove`` (``--robot ros``): simulated trial time, wall time, control steps per wall second, missed ticks,
  and whether the two trials took the same primitives to the same outcome.

Run: ``.venv/bin/python benchmarks/bench_ros.py [--robot baxter|wam] [--seconds 5] [--task glove]``
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from dressbot.control import ResolvedRateController  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _serve(robot: str, uri: str, log_dir: str, scenario: str | None = None) -> subprocess.Popen[bytes]:
    from dressbot.ros.master import loopback_env

    env = loopback_env()
    env.update(ROS_MASTER_URI=uri, ROS_LOG_DIR=log_dir,
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")]))
    extra = [] if scenario is None else ["--scenario", scenario]
    return subprocess.Popen([sys.executable, "-m", "dressbot.cli.main", "ros", "serve", "--robot", robot,
                             "--camera-rate", "0", "--ros-master", uri, *extra], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def glove_task(seed: int) -> int:
    """The glove trial in process and over ROS (see the module docstring)."""
    from dataclasses import replace

    from dressbot.ros.connect import init_node
    from dressbot.ros.master import MasterProcess
    from dressbot.ros.tasks import connect_task
    from dressbot.tasks.glove.config import GloveTaskConfig
    from dressbot.tasks.glove.trial import make_scenario, run_trial
    from dressbot.tasks.glove.world import GloveWorld
    from dressbot.tasks.remote import install_connector

    cfg = replace(GloveTaskConfig(), perception="ground_truth")
    scen = make_scenario({"scenario": "table1"}, seed)
    out = {}
    ticks: list[float] = []  # wall clock at the end of every control step of the running trial
    tick = GloveWorld.tick

    def timed_tick(self: GloveWorld, *a: object, **k: object) -> None:
        tick(self, *a, **k)  # type: ignore[arg-type]
        ticks.append(time.perf_counter())

    GloveWorld.tick = timed_tick  # type: ignore[method-assign]
    loops = {}
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    w0 = time.perf_counter()
    res, world = run_trial("ours", scen, seed, replace(cfg, robot_backend="sim"))
    world.close()
    out["in process"] = (res, time.perf_counter() - w0, 0)
    loops["in process"] = (ticks[0] - w0, (len(ticks) - 1) / (ticks[-1] - ticks[0]))
    ticks.clear()
    log_dir = tempfile.mkdtemp(prefix="bench-ros-")
    os.environ["ROS_LOG_DIR"] = log_dir
    with MasterProcess(log_dir=log_dir) as master:
        server = _serve("baxter", master.uri, log_dir, scenario="glove")
        try:
            _wait_publisher(master.uri, "/dressbot/sim/scene")
            init_node(master.uri)
            install_connector(connect_task)
            w0 = time.perf_counter()
            res, world = run_trial("ours", scen, seed, replace(cfg, robot_backend="ros"))
            overruns = world.robot.overruns
            world.close()
            out["over ROS"] = (res, time.perf_counter() - w0, overruns)
            loops["over ROS"] = (ticks[0] - w0, (len(ticks) - 1) / (ticks[-1] - ticks[0]))
        finally:
            server.send_signal(signal.SIGINT)
            server.wait(timeout=10)
    print(f"\nglove trial seed {seed} (ours, ground-truth perception, {cfg.control.rate_hz:.0f} Hz control)")
    seqs = {}
    for name, (r, wall, over) in out.items():
        steps = round(r.time_s * cfg.control.rate_hz)
        seqs[name] = [(s["primitive"], s.get("outcome")) for s in r.metrics["sequence"]]
        setup_s, rate = loops[name]
        print(f"  {name:<10}  {'success' if r.success else 'failure'}, {len(seqs[name])} primitives, "
              f"{r.time_s:6.2f} s simulated ({steps} steps) in {wall:6.1f} s wall, {setup_s:5.1f} s of it set-up; "
              f"trial loop {rate:6.1f} control steps per wall s ({rate / cfg.control.rate_hz:.2f}x the "
              f"{cfg.control.rate_hz:.0f} Hz of real time), {over} missed ticks")
    print(f"  same primitive sequence and outcome: {seqs['in process'] == seqs['over ROS']}")
    return 0


def _wait_publisher(uri: str, topic: str) -> None:
    import xmlrpc.client

    proxy = xmlrpc.client.ServerProxy(uri)
    for _ in range(600):
        _, _, (pubs, _, _) = proxy.getSystemState("/bench")
        if any(t == topic and n for t, n in pubs):
            return
        time.sleep(0.05)
    raise SystemExit(f"nothing publishes {topic}")


def step_response(robot, arm, joint: int = 1, speed: float = 0.3, now_wall=time.monotonic) -> tuple[float, float]:
    """(simulated, wall) seconds from a velocity step command to a state showing 10 % of it."""
    qd = np.zeros(len(arm.joint_names))
    for _ in range(30):  # at rest
        arm.command_joint_velocities(qd)
        robot.step()
    qd[joint] = speed
    t0, w0 = robot.now(), now_wall()
    arm.command_joint_velocities(qd)
    while abs(arm.qd()[joint]) < 0.1 * speed:
        if hasattr(robot, "_state_cond"):  # a ROS client: wait for the next joint state, not a whole step
            with robot._state_cond:
                robot._state_cond.wait(0.0005)
        else:  # in process: advance one physics timestep (2 ms) at a time, for the same resolution
            robot.world.step(1)
    t1, w1 = robot.now(), now_wall()
    arm.halt()
    for _ in range(50):
        robot.step()
    return t1 - t0, w1 - w0


def served_rate(robot, seconds: float) -> tuple[float, float]:
    """Joint-state messages per second of the served robot, on the simulated and on the wall clock."""
    import rospy
    from sensor_msgs.msg import JointState

    stamps, walls = [], []

    def cb(msg: JointState) -> None:
        stamps.append(msg.header.stamp.to_sec())
        walls.append(time.monotonic())

    sub = rospy.Subscriber(robot.state_topic, JointState, cb, queue_size=1000, tcp_nodelay=True)
    time.sleep(0.5 + seconds)
    sub.unregister()
    s, w = np.array(stamps[20:]), np.array(walls[20:])
    return (len(s) - 1) / (s[-1] - s[0]), (len(w) - 1) / (w[-1] - w[0])


def control_loop(robot, arm, seconds: float) -> dict[str, float]:
    """Resolved-rate tracking of a 3 cm circle for ``seconds`` of robot time."""
    ctl = ResolvedRateController(gain_per_s=2.0)
    p0, R0 = arm.tip_pose()
    steps, work = 0, []
    t_start, w_start = robot.now(), time.perf_counter()
    while robot.now() - t_start < seconds:
        c0 = time.process_time()
        s = robot.now() - t_start
        p_des = p0 + 0.03 * np.array([np.cos(2 * s) - 1.0, np.sin(2 * s), 0.0])
        arm.command_joint_velocities(ctl.command(arm, p_des, R0))
        work.append(time.process_time() - c0)
        robot.step()
        steps += 1
    wall = time.perf_counter() - w_start
    return {"steps": steps, "wall_s": wall, "robot_s": robot.now() - t_start, "steps_per_wall_s": steps / wall,
            "work_ms": 1e3 * statistics.median(work)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot", choices=("baxter", "wam"), default="baxter")
    parser.add_argument("--seconds", type=float, default=5.0, help="robot time of each control loop [s]")
    parser.add_argument("--repeats", type=int, default=5, help="round-trip measurements")
    parser.add_argument("--task", choices=("glove",), default=None, help="measure a task's loop instead")
    parser.add_argument("--glove-seed", type=int, default=3)
    args = parser.parse_args()
    if args.task == "glove":
        return glove_task(args.glove_seed)

    from dressbot.ros.connect import connect
    from dressbot.ros.master import MasterProcess
    from dressbot.ros.serve import ServeConfig, build_served_world
    from dressbot.sim import MujocoRobot

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    # in process (the reference)
    ref = MujocoRobot(build_served_world(ServeConfig(args.robot, camera_rate_hz=0)), args.robot)
    ref_arm = ref.arm(next(iter(ref.arms)))
    resp_in = [step_response(ref, ref_arm)[0] for _ in range(args.repeats)]
    loop_in = control_loop(ref, ref_arm, args.seconds)
    ref.close()

    log_dir = tempfile.mkdtemp(prefix="bench-ros-")
    os.environ["ROS_LOG_DIR"] = log_dir
    with MasterProcess(log_dir=log_dir) as master:
        server = _serve(args.robot, master.uri, log_dir)
        try:
            _wait_publisher(master.uri, "/robot/joint_states" if args.robot == "baxter" else "/wam/joint_states")
            robot = connect(args.robot, master.uri)
            arm = robot.arm(next(iter(robot.arms)))
            served = served_rate(robot, 2.0)
            resp = [step_response(robot, arm) for _ in range(args.repeats)]
            grip = []
            if args.robot == "baxter":
                for _ in range(args.repeats):
                    w0 = time.perf_counter()
                    arm.close_gripper()
                    arm.open_gripper()
                    grip.append((time.perf_counter() - w0) / 2)
            loop_ros = control_loop(robot, arm, args.seconds)
            overruns = robot.overruns
            robot.close()
        finally:
            server.send_signal(signal.SIGINT)
            server.wait(timeout=10)

    ms = 1e3
    r_sim = statistics.median(r[0] for r in resp)
    r_wall = statistics.median(r[1] for r in resp)
    r_in = statistics.median(resp_in)
    print(f"\n{args.robot}: command-to-state round trip (velocity step -> state showing 10 % of it), medians "
          f"of {args.repeats}")
    print(f"  in process (the arm's own response)  {r_in * ms:7.1f} ms simulated")
    print(f"  over ROS                             {r_sim * ms:7.1f} ms simulated, {r_wall * ms:7.1f} ms wall")
    print(f"  ROS adds                             {(r_sim - r_in) * ms:7.1f} ms simulated "
          f"(ratio to in process {r_sim / r_in:.2f})")
    if grip:
        print(f"  gripper command -> acknowledging state  {statistics.median(grip) * ms:.1f} ms wall")
    nominal = 100.0 if args.robot == "baxter" else 250.0
    print(f"\nserved joint states ({nominal:.0f} Hz nominal): {served[0]:.1f} Hz on the simulated clock, "
          f"{served[1]:.1f} Hz on the wall clock (real-time factor {served[1] / served[0]:.3f})")
    rt_in = loop_in["robot_s"] / loop_in["wall_s"]
    rate_ros = loop_ros["steps"] / loop_ros["robot_s"]
    print(f"\ncontrol loop (resolved rate, {args.seconds:.0f} s of robot time)")
    print(f"  in process: {loop_in['steps_per_wall_s']:8.0f} steps/s ({rt_in:.1f}x real time), "
          f"work {loop_in['work_ms']:.3f} ms/step")
    print(f"  over ROS:   {loop_ros['steps_per_wall_s']:8.1f} steps per wall s, {rate_ros:.1f} steps per robot s "
          f"(target {1 / 0.01:.0f}), {overruns} overruns, work {loop_ros['work_ms']:.3f} ms/step")
    speedup = loop_in["steps_per_wall_s"] / loop_ros["steps_per_wall_s"]
    print(f"  ratios: in-process steps/s over ROS steps/s {speedup:.1f}; "
          f"ROS rate reached / target {rate_ros / 100.0:.3f}; ROS work / in-process work "
          f"{loop_ros['work_ms'] / loop_in['work_ms']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

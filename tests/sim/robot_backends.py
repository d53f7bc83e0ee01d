"""The robot-protocol backends the conformance suite runs against, and a test garment.

A new backend joins the suite by adding a factory to :data:`FACTORIES`: ``factory(robot_name, seed,
safety_config) -> Robot``, and its timing tolerances to :data:`TOLERANCES`.

The ``ros`` backend is a :class:`~dressbot.ros.baxter.RosBaxter` / :class:`~dressbot.ros.wam.RosWam`
talking over ROS to ``dressbot ros serve`` run in this process (a :class:`~dressbot.ros.serve.RosServer`
thread) on a master of its own on a free loopback port; its ``sim`` is the served world's simulator
access (the suite's scene set-up; a real robot has none). It is skipped only if ROS is not installed.
"""

from __future__ import annotations

import atexit
import importlib.util
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from dressbot.control.safety import SafetyConfig
from dressbot.sim import KinematicRobot, MujocoRobot, SceneBuilder


def mujoco_robot(robot: str, seed: int, safety: SafetyConfig) -> Any:
    b = SceneBuilder(floor=False)
    b.add_robot(robot)
    b.safety = safety
    return MujocoRobot(b.build(seed=seed))


def kinematic_robot(robot: str, seed: int, safety: SafetyConfig) -> Any:
    return KinematicRobot(robot, safety=safety, seed=seed)


def ros_available() -> bool:
    """Whether ROS 1 (rospy and rosmaster) is installed here."""
    return importlib.util.find_spec("rospy") is not None and shutil.which("rosmaster") is not None


_ROS_SESSION: dict[str, Any] = {}


def ros_session() -> str:
    """This test process's ROS node, on a master of its own (started once, stopped at exit); its URI."""
    if "uri" in _ROS_SESSION:
        return str(_ROS_SESSION["uri"])
    from dressbot.ros.master import MasterProcess, loopback_env

    log_dir = tempfile.mkdtemp(prefix="dressbot-ros-log-")
    os.environ["ROS_LOG_DIR"] = log_dir
    os.environ["ROS_HOME"] = log_dir
    master = MasterProcess(log_dir=log_dir)
    atexit.register(master.stop)
    atexit.register(shutil.rmtree, log_dir, True)
    os.environ.update(loopback_env())
    os.environ["ROS_MASTER_URI"] = master.uri
    import rosgraph
    import rospy

    rosgraph.Master("/dressbot_tests").setParam("/use_sim_time", True)  # as dressbot ros serve sets it
    rospy.init_node("dressbot_tests", anonymous=True, disable_signals=True, disable_rosout=True)
    _ROS_SESSION.update(uri=master.uri, master=master)
    return master.uri


class ServedSimAccess:
    """The served world's simulator access, for the suite's set-up (teleport waits until the client's
    joint states show the new configuration)."""

    def __init__(self, client: Any, server: Any) -> None:
        self._client = client
        self._server = server
        self.world = server.world

    def teleport(self, arm: str, q_rad: Any) -> None:
        q = np.asarray(q_rad, dtype=float)
        with self._server.lock:
            self._server.robot.sim.teleport(arm, q)
            t_set = self._server.world.time_s
        deadline = time.monotonic() + 5.0
        while True:
            st = self._client.arm(arm).joint_state()
            if st.stamp_s > t_set and np.allclose(st.q_rad, q, atol=1e-6):
                return
            assert time.monotonic() < deadline, "the teleported configuration never reached the client"
            time.sleep(0.002)

    def add_garment(self, garment: Any) -> None:
        with self._server.lock:
            self._server.robot.sim.add_garment(garment)

    def true_external_force(self, arm: str) -> np.ndarray:
        with self._server.lock:
            return self._server.robot.sim.true_external_force(arm)

    def set_joint_positions(self, positions: Mapping[str, float]) -> None:
        with self._server.lock:
            self._server.robot.sim.set_joint_positions(positions)


class ServedRosRobot:
    """A ROS client robot plus the in-process server it talks to (closed together)."""

    def __init__(self, client: Any, server: Any) -> None:
        self._client = client
        self.server = server
        self._sim = ServedSimAccess(client, server)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._client, name)

    @property
    def arms(self) -> Any:
        return self._client.arms

    @property
    def sim(self) -> ServedSimAccess:
        return self._sim

    def move_joints(self, targets_rad: Any, duration_s: float | None = None, should_stop: Any = None) -> Any:
        return self._client.move_joints(targets_rad, duration_s, should_stop)

    def close(self) -> None:
        if self in _LIVE:
            _LIVE.remove(self)
        try:
            self._client.close()
        finally:
            self.server.stop()


def serve_in_process(robot: str, seed: int = 0, **config: Any) -> Any:
    """Start ``dressbot ros serve`` for ``robot`` in this process (on :func:`ros_session`'s master)."""
    if not ros_available():
        pytest.skip("ROS 1 is not installed (scripts/setup.sh installs it)")
    ros_session()
    from dressbot.ros.serve import RosServer, ServeConfig

    # each served world starts at t = 0: offset its clock past the previous one's (time never goes back)
    offset = _ROS_SESSION.get("clock_offset_s", 0.0) + 1000.0
    _ROS_SESSION["clock_offset_s"] = offset
    return RosServer(ServeConfig(robot, seed=seed, camera_rate_hz=config.pop("camera_rate_hz", 0.0),
                                 clock_offset_s=offset, **config)).start()


_LIVE: list[Any] = []


def ros_robot(robot: str, seed: int, safety: SafetyConfig) -> Any:
    """A ROS client of an in-process served robot. A master serves one robot at a time (as a real
    robot's master does): making a new one closes the previous one."""
    while _LIVE:
        _LIVE.pop().close()
    server = serve_in_process(robot, seed)
    from dressbot.ros.connect import connect

    try:
        client = connect(robot, ros_session(), safety=safety)
    except Exception:
        server.stop()
        raise
    made = ServedRosRobot(client, server)
    _LIVE.append(made)
    return made


FACTORIES: dict[str, Callable[[str, int, SafetyConfig], Any]] = {
    "mujoco": mujoco_robot,
    "kinematic": kinematic_robot,
    "ros": ros_robot,
}


@dataclass(frozen=True)
class Timing:
    """How a backend's clock and replay may differ from the ideal.

    Attributes:
        clock_tick_s: resolution of the robot's clock seen by a client (0: steps are exact periods).
        stamp_s: largest age of the latest joint state right after a step [s].
        replay_rad: largest joint difference between two runs of the same commands and seed (0: exact).
        arrival_s: how much the delays with which two commands reach the robot may differ [s] (0: none).
    """

    clock_tick_s: float = 0.0
    stamp_s: float = 0.0
    replay_rad: float = 0.0
    arrival_s: float = 0.0


#: In process, time is the simulation's and steps are exact. Over ROS (real time, the simulated clock on
#: /clock in 2 ms ticks) a step ends at the first clock tick at or after its target, and the latest joint
#: state is at most one joint-state period (Baxter 10 ms) plus a tick old. Two runs of the same commands
#: differ by when each command and the garment's grasp reach the robot: a command one step (10 ms) late at
#: 0.1 rad/s is 1 mrad, the 4 N pull through the position servos' compliance deflects a joint by ~8 mrad
#: over ~0.1 s, so a grasp a step or two apart in time gives a few mrad; measured 0.4-3.6 mrad on an idle
#: machine, up to 10 mrad at a load average of 10 on 2 cores: 15 mrad bounds it. Two commands' delays
#: to the robot (transport, the robot's tick) differ by a few ms on an idle machine; at a load average of
#: 10-14 on 2 cores a full suite run saw 52 ms (a velocity test 10.5 mrad short at 0.2 rad/s): 60 ms bounds it.
TOLERANCES: dict[str, Timing] = {
    "mujoco": Timing(),
    "kinematic": Timing(),
    "ros": Timing(clock_tick_s=0.002, stamp_s=0.012, replay_rad=0.015, arrival_s=0.06),
}


class AnchorGarment:
    """A fabric point at ``anchor`` (3,) [m]: a gripper closing within ``radius_m`` of it holds it, and a
    held point pulls the gripper with the constant force ``force_n`` (3,) [N]."""

    def __init__(self, anchor: np.ndarray, force_n: np.ndarray, radius_m: float = 0.03) -> None:
        self.anchor = np.asarray(anchor, dtype=float)
        self.force_n = np.asarray(force_n, dtype=float)
        self.radius_m = radius_m
        self.held: set[str] = set()
        self.calls = 0

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, Any]) -> Mapping[str, np.ndarray]:
        self.calls += 1
        out = {}
        for name, g in grippers.items():
            if not g.closed:
                self.held.discard(name)
            elif name not in self.held and float(np.linalg.norm(g.p_world_m - self.anchor)) <= self.radius_m:
                self.held.add(name)
            out[name] = self.force_n.copy() if name in self.held else np.zeros(3)
        return out

    def holds(self, arm: str) -> bool:
        return arm in self.held

"""Failure behaviour of the ROS adapters (issue 14, item 5): stale joint states, robot disabled, commands
reaching no robot, master lost. Each stops the task with a clear RobotConnectionError, the arm holds, and
nothing keeps commanding."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from dressbot.control.safety import SafetyConfig
from dressbot.core.errors import RobotConnectionError
from sim.robot_backends import ros_available, ros_robot, ros_session

pytestmark = pytest.mark.skipif(not ros_available(), reason="ROS 1 is not installed (scripts/setup.sh installs it)")

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
#: after the arm was told to hold, its joints are slower than this [rad/s] (the servos brake 0.3 rad/s
#: within ~0.05 s)
HELD_RAD_S = 0.02


class Counter:
    """Counts the messages on a topic (from any publisher, this process's included)."""

    def __init__(self, topic: str, msg_type: object) -> None:
        import rospy

        self.n = 0
        self._lock = threading.Lock()
        self.sub = rospy.Subscriber(topic, msg_type, self._cb, tcp_nodelay=True)

    def _cb(self, msg: object) -> None:
        with self._lock:
            self.n += 1

    def wait_connected(self) -> None:
        deadline = time.monotonic() + 5
        while self.sub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.005)

    def close(self) -> None:
        self.sub.unregister()


@pytest.fixture(autouse=True)
def _messages():
    from dressbot.ros.messages import ensure_messages

    ensure_messages()


def _command_until_failure(robot, arm, qd, max_steps=200):
    with pytest.raises(RobotConnectionError) as info:
        for _ in range(max_steps):
            arm.command_joint_velocities(qd)
            robot.step()
    return info.value


def _wait_sim(server, duration_s):
    t_end, wall_end = server.world.time_s + duration_s, time.monotonic() + 20 * duration_s
    while server.world.time_s < t_end and time.monotonic() < wall_end:
        time.sleep(0.005)


def _assert_quiet_and_holding(robot, arm_name, counter):
    """Nothing is published after the failure's one hold command, and the served arm stands still half a
    simulated second later (its servos settle within ~0.3 s)."""
    _wait_sim(robot.server, 0.05)
    n = counter.n
    _wait_sim(robot.server, 0.5)  # > the command timeout: a re-sending thread would have sent ~50 messages
    assert counter.n == n, "the adapter kept commanding after the failure"
    with robot.server.lock:
        qd = robot.server.robot.arm(arm_name).qd()
    assert float(np.max(np.abs(qd))) < HELD_RAD_S


def _moving(robot_name):
    robot = ros_robot(robot_name, 0, SafetyConfig())
    arm = robot.arm(next(iter(robot.arms)))
    qd = np.zeros(len(arm.joint_names))
    qd[0] = 0.3 if arm.q()[0] < 0 else -0.3
    for _ in range(10):
        arm.command_joint_velocities(qd)
        robot.step()
    return robot, arm, qd


def test_stale_joint_states_stop_the_task_and_the_arm_holds():
    from baxter_core_msgs.msg import JointCommand

    robot, arm, qd = _moving("baxter")
    counter = Counter("/robot/limb/left/joint_command", JointCommand)
    try:
        counter.wait_connected()
        robot.server.pause_joint_states()  # the clock runs on, the joint states stop
        err = _command_until_failure(robot, arm, qd)
        assert "stale joint states" in str(err)
        with pytest.raises(RobotConnectionError):  # latched
            arm.q()
        robot.server.pause_joint_states(False)
        _assert_quiet_and_holding(robot, "left", counter)
        with pytest.raises(RobotConnectionError, match="stale"):  # still latched with fresh states
            arm.command_joint_velocities(qd)
    finally:
        counter.close()
        robot.close()


def test_wam_estop_stops_the_task_and_the_arm_holds():
    from wam_msgs.msg import RTJointVel

    robot, arm, qd = _moving("wam")
    counter = Counter("/wam/jnt_vel_cmd", RTJointVel)
    try:
        counter.wait_connected()
        robot.server.set_enabled(False)  # e-stop: wam_node stops publishing
        err = _command_until_failure(robot, arm, qd)
        assert "stale joint states" in str(err)
        _assert_quiet_and_holding(robot, "arm", counter)
    finally:
        counter.close()
        robot.close()


def test_baxter_disabled_stops_the_task_and_the_arm_holds():
    import rospy
    from baxter_core_msgs.msg import JointCommand
    from std_msgs.msg import Bool

    robot, arm, qd = _moving("baxter")
    counter = Counter("/robot/limb/left/joint_command", JointCommand)
    other = rospy.Publisher("/robot/set_super_enable", Bool, queue_size=1)  # e.g. another node, the e-stop
    try:
        counter.wait_connected()
        deadline = time.monotonic() + 5
        while other.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.005)
        other.publish(Bool(False))
        err = _command_until_failure(robot, arm, qd)
        assert "disabled" in str(err)
        _assert_quiet_and_holding(robot, "left", counter)
    finally:
        other.unregister()
        counter.close()
        robot.close()


def test_the_task_stopping_to_command_is_no_failure():
    """The protocol's command timeout (the task stops re-commanding) holds the arm without an error."""
    robot, arm, qd = _moving("baxter")
    try:
        for _ in range(60):  # the 0.2 s timeout, then the servos' ~0.3 s to settle
            robot.step()
        assert robot.failure is None
        assert float(np.max(np.abs(arm.qd()))) < HELD_RAD_S
        arm.command_joint_velocities(np.zeros(len(qd)))  # commanding again is fine
    finally:
        robot.close()


def _client(master_uri, robot_name, tmp_path):
    env = _child_env(tmp_path)
    env["ROS_MASTER_URI"] = master_uri
    client = subprocess.Popen([sys.executable, str(HERE / "failure_client.py"), master_uri, robot_name], env=env,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert client.stdout is not None
    line = client.stdout.readline()
    if line.strip() != "commanding":
        client.kill()
        raise AssertionError(f"client did not start: {line} {client.stderr.read() if client.stderr else ''}")
    return client


def _report(client):
    out, err = client.communicate("go\n", timeout=60)
    try:
        return json.loads(out.strip().splitlines()[-1])
    except (json.JSONDecodeError, IndexError):
        raise AssertionError(f"client failed: {out} {err}") from None


def _wait_for_publisher(master_uri, topic, timeout_s=30.0):
    import xmlrpc.client

    proxy = xmlrpc.client.ServerProxy(master_uri)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        _, _, (pubs, _, _) = proxy.getSystemState("/dressbot_tests_probe")
        if any(t == topic and nodes for t, nodes in pubs):
            return
        time.sleep(0.05)
    raise AssertionError(f"nothing publishes {topic} on {master_uri}")


def _child_env(tmp_path):
    from dressbot.ros.master import loopback_env

    env = loopback_env()
    env.update(MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), ROS_LOG_DIR=str(tmp_path),
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")]))
    return env


@pytest.mark.parametrize("robot_name", ["baxter", "wam"])
def test_commands_reaching_no_robot_are_a_command_timeout_failure(robot_name, tmp_path):
    """The robot (served here) stops subscribing to commands while its states keep coming: the client
    (another process) stops with a clear error once the robot's command timeout has made it hold."""
    from sim.robot_backends import serve_in_process

    server = serve_in_process(robot_name)
    client = None
    try:
        client = _client(ros_session(), robot_name, tmp_path)
        server.drop_command_subscribers()
        report = _report(client)
        assert report["error"] == "RobotConnectionError"
        assert "reach no robot" in report["message"]
        timeout = 0.2 if robot_name == "baxter" else 0.3
        assert report["detected_after_ros_s"] >= timeout  # not before the robot itself held
        assert report["commands_after_failure"] == 0
        with server.lock:
            qd = server.robot.arm(next(iter(server.robot.arms))).qd()
        assert float(np.max(np.abs(qd))) < HELD_RAD_S
    finally:
        if client is not None and client.poll() is None:
            client.kill()
        server.stop()


def test_master_lost_stops_the_task_and_the_arm_holds(tmp_path):
    """The master of a served Baxter is killed while a client commands it (all in child processes)."""
    from dressbot.ros.master import MasterProcess

    ros_session()  # (this process's ROS environment; the scenario has its own master)
    master = MasterProcess(log_dir=tmp_path)
    env = _child_env(tmp_path)
    env["ROS_MASTER_URI"] = master.uri
    server = subprocess.Popen([sys.executable, "-m", "dressbot.cli.main", "ros", "serve", "--robot", "baxter",
                               "--camera-rate", "0", "--ros-master", master.uri], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    client = None
    try:
        _wait_for_publisher(master.uri, "/robot/joint_states")  # the server is up and /use_sim_time set
        client = _client(master.uri, "baxter", tmp_path)
        master.kill()
        report = _report(client)
        assert report["error"] == "RobotConnectionError"
        assert "master" in report["message"]
        assert report["detected_after_s"] < 2.0  # the watchdog asks every 0.5 s
        assert report["commands_after_failure"] == 0
        assert report["max_speed_after_rad_s"] < HELD_RAD_S
    finally:
        if client is not None and client.poll() is None:
            client.kill()
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
        master.stop()

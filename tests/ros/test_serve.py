"""``dressbot ros serve`` as a process: the real robots' rates (within 5 %, on the simulated clock, as
``rostopic hz`` reports it under ``/use_sim_time``), cameras and /tf, bad scenarios refused. How closely
the served world keeps the wall clock is measured in ``benchmarks/bench_ros.py``."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from sim.robot_backends import _ROS_SESSION, ros_available, ros_session

pytestmark = pytest.mark.skipif(not ros_available(), reason="ROS 1 is not installed (scripts/setup.sh installs it)")

ROOT = Path(__file__).resolve().parents[2]


def _env(tmp_path):
    from dressbot.ros.master import loopback_env

    env = loopback_env()
    env.update(MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"), ROS_LOG_DIR=str(tmp_path),
               ROS_MASTER_URI=ros_session(),
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")]))
    return env


class Served:
    """``dressbot ros serve`` in a child process on this test process's master (its clock offset past
    every earlier served world's, so time never goes back)."""

    def __init__(self, robot, tmp_path, camera_rate=0.0, scenario=None):
        offset = _ROS_SESSION.get("clock_offset_s", 0.0) + 1000.0
        _ROS_SESSION["clock_offset_s"] = offset
        extra = [] if scenario is None else ["--scenario", scenario]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "dressbot.cli.main", "ros", "serve", "--robot", robot, "--camera-rate",
             str(camera_rate), "--clock-offset", str(offset), "--ros-master", ros_session(), *extra],
            env=_env(tmp_path), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def wait_for_scene(self, timeout_s=180.0):
        """Until the server offers task scenes (its ``/dressbot/sim/scene``; building a task scene and
        importing MuJoCo take a while on a loaded machine)."""
        from dressbot.ros.tasks import served

        deadline = time.monotonic() + timeout_s
        while not served(ros_session()):
            assert self.proc.poll() is None, self.proc.stderr.read()
            assert time.monotonic() < deadline, "dressbot ros serve never offered its scene"
            time.sleep(0.2)

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


class Recorder:
    """Header stamps and wall-clock arrival times of a topic's messages."""

    def __init__(self, topic, msg_type):
        import rospy

        self.stamps, self.walls, self.msgs = [], [], []
        self._lock = threading.Lock()
        self.sub = rospy.Subscriber(topic, msg_type, self._cb, tcp_nodelay=True, queue_size=1000)

    def _cb(self, msg):
        with self._lock:
            self.stamps.append(msg.header.stamp.to_sec())
            self.walls.append(time.monotonic())
            self.msgs.append(msg)

    def wait(self, n, timeout_s=20.0):
        deadline = time.monotonic() + timeout_s
        while len(self.stamps) < n and time.monotonic() < deadline:
            time.sleep(0.01)
        assert len(self.stamps) >= n, f"only {len(self.stamps)} messages on {self.sub.resolved_name}"

    def rates(self, skip):
        """Rate over the messages after the first ``skip``: on their stamps and on the wall clock [Hz]."""
        with self._lock:
            s, w = np.array(self.stamps[skip:]), np.array(self.walls[skip:])
        return (len(s) - 1) / (s[-1] - s[0]), (len(w) - 1) / (w[-1] - w[0])

    def close(self):
        self.sub.unregister()


@pytest.mark.parametrize(("robot", "topic", "rate_hz"), [("baxter", "/robot/joint_states", 100.0),
                                                         ("wam", "/wam/joint_states", 250.0)])
def test_joint_states_at_the_real_robots_rate(robot, topic, rate_hz, tmp_path):
    from sensor_msgs.msg import JointState

    served = Served(robot, tmp_path)
    rec = Recorder(topic, JointState)
    hz = None
    try:
        rec.wait(20)
        n0 = len(rec.stamps)
        rec.wait(n0 + int(2.0 * rate_hz))
        sim_hz, _ = rec.rates(skip=n0)  # (the wall-clock rate is a performance number: bench_ros.py)
        assert sim_hz == pytest.approx(rate_hz, rel=0.05)
        if robot == "baxter":  # the ROS tool itself, on the simulated clock (/use_sim_time)
            hz = subprocess.Popen(["rostopic", "hz", "-w", "100", topic], env=_env(tmp_path),
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            time.sleep(3.0)
            hz.send_signal(signal.SIGINT)
            out = hz.communicate(timeout=10)[0]
            reported = [float(x) for x in re.findall(r"average rate: ([0-9.]+)", out)]
            assert reported, out
            assert reported[-1] == pytest.approx(rate_hz, rel=0.05)
    finally:
        if hz is not None and hz.poll() is None:
            hz.kill()
        rec.close()
        served.stop()


def test_cameras_and_tf_are_served(tmp_path):
    from sensor_msgs.msg import CameraInfo, Image
    from tf2_msgs.msg import TFMessage

    served = Served("wam", tmp_path, camera_rate=10.0)
    recs = {"rgb": Recorder("/scene/rgb/image_raw", Image), "depth": Recorder("/scene/depth/image_raw", Image),
            "info": Recorder("/scene/rgb/camera_info", CameraInfo)}
    import rospy

    tfs = []
    tf_sub = rospy.Subscriber("/tf_static", TFMessage, lambda m: tfs.extend(m.transforms))
    try:
        for r in recs.values():
            r.wait(2)
        rgb, depth, info = recs["rgb"].msgs[-1], recs["depth"].msgs[-1], recs["info"].msgs[-1]
        assert (rgb.width, rgb.height, rgb.encoding, len(rgb.data)) == (320, 240, "rgb8", 320 * 240 * 3)
        d = np.frombuffer(depth.data, dtype="<f4").reshape(240, 320)
        assert depth.encoding == "32FC1" and np.all(d >= 0) and np.any(d > 0)
        from dressbot.sim import intrinsics_from_fovy

        np.testing.assert_allclose(np.reshape(info.K, (3, 3)), intrinsics_from_fovy(50.0, 320, 240))
        assert info.header.frame_id == rgb.header.frame_id == "scene_optical"
        # images at the camera rate on the simulated clock
        stamps = np.diff(recs["rgb"].stamps[-2:])
        assert stamps[0] == pytest.approx(0.1, abs=0.003)
        deadline = time.monotonic() + 5
        while not tfs and time.monotonic() < deadline:
            time.sleep(0.01)
        assert any(t.header.frame_id == "world" and t.child_frame_id == "wam/base_link" for t in tfs)
        # the camera protocol over these topics, against the same camera in process
        from dressbot.ros.camera import RosCamera
        from dressbot.ros.serve import ServeConfig, build_served_world
        from dressbot.sim import CameraInterface

        world = build_served_world(ServeConfig("wam"))
        ref = world.camera("scene")
        cam = RosCamera("scene")
        try:
            assert isinstance(cam, CameraInterface)
            assert (cam.width, cam.height) == (320, 240)
            np.testing.assert_allclose(cam.K, ref.K)
            np.testing.assert_allclose(cam.T_world_camera, ref.T_world_camera, atol=1e-9)
            rgb, dep = cam.rgbd()
            assert rgb.shape == (240, 320, 3) and rgb.dtype == np.uint8 and dep.dtype == np.float32
            # a still scene: the served images are the in-process rendering of it (the served arm has
            # settled on its servos by a fraction of a millimetre, which moves a few silhouette pixels)
            ref_rgb, ref_depth = ref.rgbd()
            assert float(np.mean(np.abs(rgb.astype(int) - ref_rgb.astype(int)))) < 2.0
            both = (dep > 0) & (ref_depth > 0)
            assert np.count_nonzero(both) > 500
            assert float(np.mean(np.abs(dep[both] - ref_depth[both]) < 0.01)) > 0.95
        finally:
            cam.close()
            world.close()
    finally:
        tf_sub.unregister()
        for r in recs.values():
            r.close()
        served.stop()


def test_serve_refuses_a_scenario_of_the_other_robot(tmp_path):
    from dressbot.core.errors import ConfigError
    from dressbot.ros.serve import ServeConfig, scene_builder

    out = subprocess.run([sys.executable, "-m", "dressbot.cli.main", "ros", "serve", "--robot", "baxter",
                          "--scenario", "shoe"], env=_env(tmp_path), capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert "scenario 'shoe' runs on the wam, not on the baxter" in out.stderr
    with pytest.raises(ConfigError, match="runs on the baxter"):
        scene_builder(ServeConfig("wam", "glove"))


def test_scenarios_are_the_tasks_served_scenes():
    """Every task's scenario is served by the task's own scene code; another robot's is refused."""
    from dressbot.core.errors import ConfigError
    from dressbot.ros.serve import ServeConfig, scene_builder
    from dressbot.tasks.remote import SceneRequest

    assert scene_builder(ServeConfig("baxter", "glove", seed=3)) == SceneRequest("glove", "baxter", 3)
    assert scene_builder(ServeConfig("wam", "shoe")) == SceneRequest("shoe", "wam", 0)
    assert scene_builder(ServeConfig("baxter", "jacket", seed=1)) == SceneRequest("jacket", "baxter", 1)
    assert scene_builder(ServeConfig("baxter", "tshirt", seed=1)) == SceneRequest("tshirt", "baxter", 1)
    with pytest.raises(ConfigError, match="scenario 'shoe' runs on the wam"):
        scene_builder(ServeConfig("baxter", "shoe"))

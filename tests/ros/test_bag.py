"""A trial's episode written as a rosbag that ``rosbag info`` reads, with every channel on its topic."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest
import yaml

from sim.robot_backends import ros_available

pytestmark = pytest.mark.skipif(not ros_available(), reason="ROS 1 is not installed (scripts/setup.sh installs it)")


def _episode(tmp_path):
    from dressbot.experiments.episode import EpisodeRecorder, load_episode
    from dressbot.robots import get_robot

    names = list(get_robot("baxter").arms["left"].joint_names)
    rec = EpisodeRecorder(joint_names=names, force_names=["left"], camera_names=["torso"],
                          meta={"task": "glove", "seed": 3, "robot": "baxter"})
    img = np.zeros((24, 32, 3), dtype=np.uint8)
    img[:, :16] = (200, 30, 30)
    for k in range(20):
        t = 0.01 * k
        rec.record(t, q_rad=np.full(7, 0.01 * k), qd_rad_s=np.full(7, 1.0), forces_n={"left": [0.0, 0.0, -k]},
                   state="pull" if k >= 10 else "grasp", primitive="p1",
                   images={"torso": img} if k % 10 == 0 else None)
    rec.event(0.05, "grasped", "left")
    rec.event(0.15, "safety_stop", "force_limit")
    return load_episode(rec.save(tmp_path / "trial.episode.npz"))


def test_episode_bag_is_read_by_rosbag_info_and_holds_every_channel(tmp_path):
    from dressbot.ros.bag import CommandRecord, write_episode_bag

    ep = _episode(tmp_path)
    commands = [CommandRecord(0.01 * k, "left", np.full(7, 0.1 * k)) for k in range(20)]
    path = tmp_path / "trial.bag"
    counts = write_episode_bag(ep, path, commands)
    expected = {"/robot/joint_states": 20, "/robot/limb/left/joint_command": 20, "/dressbot/wrench/left": 20,
                "/torso/rgb/image_raw": 2, "/dressbot/events": 2, "/dressbot/state": 2, "/dressbot/primitive": 1}
    assert counts == expected
    # Debian's rosbag tool (its own Python) reads it
    out = subprocess.run(["rosbag", "info", "--yaml", str(path)], capture_output=True, text=True, check=True,
                         env=dict(os.environ, ROS_LOG_DIR=str(tmp_path)), timeout=60).stdout
    info = yaml.safe_load(out)
    topics = {t["topic"]: t for t in info["topics"]}
    assert {k: topics[k]["messages"] for k in expected} == expected
    assert topics["/robot/limb/left/joint_command"]["type"] == "baxter_core_msgs/JointCommand"
    assert topics["/robot/joint_states"]["type"] == "sensor_msgs/JointState"
    assert info["start"] == pytest.approx(1.0) and info["end"] == pytest.approx(1.19)
    # and the values come back
    import rosbag

    with rosbag.Bag(str(path)) as bag:
        msgs = {topic: [] for topic in expected}
        for topic, msg, t in bag.read_messages():
            msgs[topic].append((t.to_sec(), msg))
    t, js = msgs["/robot/joint_states"][5]
    assert t == pytest.approx(1.05) and js.position == pytest.approx([0.05] * 7)
    assert js.name == ep.joint_names
    _, cmd = msgs["/robot/limb/left/joint_command"][3]
    assert cmd.mode == 2 and cmd.command == pytest.approx([0.3] * 7)
    assert msgs["/dressbot/wrench/left"][7][1].wrench.force.z == pytest.approx(-7.0)
    img = msgs["/torso/rgb/image_raw"][0][1]
    rgb = np.frombuffer(img.data, dtype=np.uint8).reshape(img.height, img.width, 3)
    assert rgb[12, 4, 0] > 150 and rgb[12, 28, 0] < 50  # the JPEG round trip keeps the picture
    events = [json.loads(m.data) for _, m in msgs["/dressbot/events"]]
    assert events[1] == {"name": "safety_stop", "detail": "force_limit"}
    assert [m.data for _, m in msgs["/dressbot/state"]] == ["grasp", "pull"]


def test_a_command_of_an_unknown_arm_is_refused(tmp_path):
    from dressbot.core.errors import InputError
    from dressbot.ros.bag import CommandRecord, write_episode_bag

    with pytest.raises(InputError, match="no arm 'tail'"):
        write_episode_bag(_episode(tmp_path), tmp_path / "x.bag", [CommandRecord(0.0, "tail", np.zeros(7))])

"""A trial's episode as a rosbag (``rosbag info``/``rosbag play``, rqt_bag, Foxglove read it).

:func:`write_episode_bag` turns a recorded :class:`~dressbot.experiments.episode.Episode` (plus, if
given, the joint velocity commands of the trial) into a ROS 1 bag on the robot's own topics:

===================================================  ====================================  ===============
topic                                                type                                  from
===================================================  ====================================  ===============
``/robot/joint_states`` (Baxter), ``/wam/joint_states``  ``sensor_msgs/JointState``        ``q_rad``, ``qd_rad_s``
``/robot/limb/<arm>/joint_command``, ``/wam/jnt_vel_cmd``  ``JointCommand`` / ``RTJointVel``  ``commands``
``/dressbot/wrench/<force name>``                    ``geometry_msgs/WrenchStamped``       ``force_n`` (world)
``/<camera>/rgb/image_raw``                          ``sensor_msgs/Image`` (rgb8)          stored images
``/dressbot/events``                                 ``std_msgs/String`` (JSON)            events
``/dressbot/state``, ``/dressbot/primitive``         ``std_msgs/String``                   labels, on change
===================================================  ====================================  ===============

Message times are the episode's time plus ``start_s`` (default 1 s, so that no stamp is zero).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.errors import InputError
from dressbot.ros.env import require_rospy
from dressbot.ros.messages import ensure_messages


class CommandRecord(NamedTuple):
    """One joint velocity command of a trial: time [s], arm name, command (n,) [rad/s]."""

    time_s: float
    arm: str
    qd_rad_s: ArrayLike


def _robot_of(episode: Any) -> str:
    robot = str(episode.meta.get("robot", ""))
    if robot in ("baxter", "wam"):
        return robot
    names = episode.joint_names
    return "wam" if any(n.startswith("wam_") for n in names) else "baxter"


def write_episode_bag(episode: Any, path: str | Path, commands: Sequence[CommandRecord] = (),
                      start_s: float = 1.0) -> dict[str, int]:
    """Write ``episode`` (and ``commands``) as a rosbag at ``path``; returns the message count per topic.

    Raises:
        InputError: a command of an unknown arm or of the wrong length.
    """
    require_rospy()
    ensure_messages()
    import rosbag
    import rospy
    from baxter_core_msgs.msg import JointCommand
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import Image, JointState
    from std_msgs.msg import String
    from wam_msgs.msg import RTJointVel

    from dressbot.robots import get_robot

    robot = _robot_of(episode)
    desc = get_robot(robot)
    js_topic = "/robot/joint_states" if robot == "baxter" else "/wam/joint_states"
    counts: dict[str, int] = {}

    def stamp(t: float) -> Any:
        return rospy.Time.from_sec(start_s + float(t))

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with rosbag.Bag(str(out), "w") as bag:
        def write(topic: str, msg: Any, t: float) -> None:
            bag.write(topic, msg, stamp(t))
            counts[topic] = counts.get(topic, 0) + 1

        names = episode.joint_names
        for i in range(len(episode)):
            t = float(episode.time_s[i])
            js = JointState(name=names, position=[float(v) for v in episode.q_rad[i]])
            qd = episode.qd_rad_s[i]
            if np.all(np.isfinite(qd)):
                js.velocity = [float(v) for v in qd]
            js.header.stamp = stamp(t)
            write(js_topic, js, t)
            for k, fname in enumerate(episode.force_names):
                f = episode.force_n[i, k]
                if np.all(np.isfinite(f)):
                    w = WrenchStamped()
                    w.header.stamp, w.header.frame_id = stamp(t), "world"
                    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f)
                    write(f"/dressbot/wrench/{fname}", w, t)
        for cmd in commands:
            if cmd.arm not in desc.arms:
                raise InputError(f"commands: {robot} has no arm {cmd.arm!r}; arms: {', '.join(desc.arms)}")
            arm = desc.arms[cmd.arm]
            qd = np.asarray(cmd.qd_rad_s, dtype=float)
            if qd.shape != (len(arm.joints),):
                raise InputError(f"commands: arm {cmd.arm!r} expects {len(arm.joints)} velocities, got {qd.shape}")
            if robot == "baxter":
                write(f"/robot/limb/{cmd.arm}/joint_command",
                      JointCommand(mode=JointCommand.VELOCITY_MODE, names=list(arm.joint_names),
                                   command=[float(v) for v in qd]), cmd.time_s)
            else:
                write("/wam/jnt_vel_cmd", RTJointVel(velocities=[float(v) for v in qd]), cmd.time_s)
        for cam in episode.camera_names:
            for step in episode.image_steps(cam):
                rgb = episode.image(cam, int(step))
                if rgb is None:
                    continue
                t = float(episode.time_s[int(step)])
                h, w = rgb.shape[:2]
                img = Image(height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w,
                            data=np.ascontiguousarray(rgb).tobytes())
                img.header.stamp, img.header.frame_id = stamp(t), f"{cam}_optical"
                write(f"/{cam}/rgb/image_raw", img, t)
        for t, name, detail in episode.events:
            write("/dressbot/events", String(json.dumps({"name": name, "detail": detail})), t)
        for topic, idx in (("/dressbot/state", episode.state_idx), ("/dressbot/primitive", episode.primitive_idx)):
            previous = None
            for i, k in enumerate(idx):
                if int(k) != previous and int(k) >= 0:
                    write(topic, String(episode.label(int(k))), float(episode.time_s[i]))
                previous = int(k)
    return counts

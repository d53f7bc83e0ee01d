"""ROS 1 adapters of the robot protocol (Baxter, WAM) and the MuJoCo world served over ROS.

An optional extra: it needs Debian's ROS 1 Python packages (``scripts/setup.sh`` installs them and links
them into ``.venv``). Nothing here is imported by the rest of dressbot; importing this package does not
import ``rospy`` (its modules do, when used).

* :func:`connect` — the one call a task CLI needs for ``--robot ros``: a node on the given master and a
  :class:`RosBaxter` or :class:`RosWam` implementing :class:`dressbot.sim.interfaces.Robot`.
* :class:`RosCamera` — :class:`dressbot.sim.interfaces.CameraInterface` over image topics and /tf.
* ``dressbot ros serve`` (:mod:`dressbot.ros.serve`) — the simulator on the real robots' topics.
* :func:`write_episode_bag` (:mod:`dressbot.ros.bag`) — a trial's episode as a rosbag.

See ``docs/ros.md``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["RosBaxter", "RosCamera", "RosWam", "connect", "write_episode_bag"]


def __getattr__(name: str) -> Any:
    if name == "connect":
        from dressbot.ros.connect import connect

        return connect
    if name == "RosBaxter":
        from dressbot.ros.baxter import RosBaxter

        return RosBaxter
    if name == "RosWam":
        from dressbot.ros.wam import RosWam

        return RosWam
    if name == "RosCamera":
        from dressbot.ros.camera import RosCamera

        return RosCamera
    if name == "write_episode_bag":
        from dressbot.ros.bag import write_episode_bag

        return write_episode_bag
    raise AttributeError(f"module 'dressbot.ros' has no attribute {name!r}")

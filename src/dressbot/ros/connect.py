"""``connect(robot, master_uri)``: the one call a task CLI needs for ``--robot ros``.

A process has one ROS node (a rospy rule); :func:`connect` creates it on first use, on the given
master, bound to the loopback interface unless ``ROS_IP``/``ROS_HOSTNAME`` say otherwise, and returns
a :class:`~dressbot.ros.baxter.RosBaxter` or :class:`~dressbot.ros.wam.RosWam` that implements the
robot protocol. With ``dressbot ros serve`` on the master, the node runs on its simulated clock.
"""

from __future__ import annotations

import os
from typing import Any
from urllib.parse import urlparse

from numpy.typing import ArrayLike

from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.core.errors import InputError, RobotConnectionError
from dressbot.ros.env import require_rospy
from dressbot.ros.master import loopback_env, master_alive
from dressbot.sim.robot_base import CONTROL_PERIOD_S

DEFAULT_MASTER_URI = "http://127.0.0.1:11311"


def check_master_uri(uri: str) -> str:
    """Validate a master URI (``http://host:port``)."""
    p = urlparse(uri)
    if p.scheme != "http" or not p.hostname or not p.port:
        raise InputError(f"--ros-master: expected http://HOST:PORT, got {uri!r}")
    return uri


def init_node(master_uri: str, name: str = "dressbot") -> None:
    """Initialise this process's rospy node on ``master_uri`` (once; later calls check the master).

    Raises:
        RobotConnectionError: no master answers, or this process's node is on another master.
    """
    require_rospy()
    import rosgraph
    import rospy

    check_master_uri(master_uri)
    if rospy.core.is_initialized():
        current = rosgraph.get_master_uri()
        if current.rstrip("/") != master_uri.rstrip("/"):
            raise RobotConnectionError(f"this process's ROS node is on {current}, not {master_uri}",
                                       hint="a process has one ROS node: use one master per process")
        return
    if not master_alive(master_uri):
        raise RobotConnectionError(f"no ROS master answers at {master_uri}",
                                   hint="start the robot's master (or `roscore -p PORT` and `dressbot ros serve`)")
    os.environ.update(loopback_env())
    os.environ["ROS_MASTER_URI"] = master_uri
    rospy.init_node(name, anonymous=True, disable_signals=True, disable_rosout=True)


def connect(robot_name: str, master_uri: str | None = None, *, base_pos: ArrayLike = (0.0, 0.0, 0.0),
            base_yaw_rad: float = 0.0, control_period_s: float = CONTROL_PERIOD_S,
            safety: SafetyConfig | None = None, wrench: WrenchEstimatorConfig | None = None,
            enable: bool = True, timeout_s: float = 5.0) -> Any:
    """A robot-protocol :class:`~dressbot.sim.interfaces.Robot` for the Baxter or WAM on ``master_uri``.

    Args:
        robot_name: ``"baxter"`` or ``"wam"``.
        master_uri: the ROS master (default ``$ROS_MASTER_URI``, else ``http://127.0.0.1:11311``).
        base_pos, base_yaw_rad: pose of the robot's base frame in the task's world frame [m, rad]
            (``dressbot ros serve`` prints the served scene's).
        control_period_s: the task's control period [s].
        safety: dressbot's safety limits, enforced before anything is published.
        wrench: the WAM's wrench-estimate filters (deadband, median window).
        enable: enable Baxter now (the WAM is activated on its pendant).
        timeout_s: longest wait for the robot's first messages [s].

    Raises:
        InputError: unknown robot or a malformed master URI.
        RobotConnectionError: no master, or the robot does not answer.
    """
    uri = master_uri or os.environ.get("ROS_MASTER_URI") or DEFAULT_MASTER_URI
    if robot_name not in ("baxter", "wam"):
        raise InputError(f"robot: expected 'baxter' or 'wam', got {robot_name!r}")
    init_node(uri)
    if robot_name == "baxter":
        from dressbot.ros.baxter import RosBaxter

        return RosBaxter(base_pos, base_yaw_rad, control_period_s, safety, enable=enable, master_uri=uri,
                         timeout_s=timeout_s)
    from dressbot.ros.wam import RosWam

    return RosWam(base_pos, base_yaw_rad, control_period_s, safety, wrench=wrench, master_uri=uri,
                  timeout_s=timeout_s)

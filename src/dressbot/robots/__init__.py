"""Robot descriptions as MJCF (radians) plus their kinematic facts.

* :mod:`dressbot.robots.baxter` — Rethink Baxter, torso with two 7-DOF arms and electric parallel grippers;
* :mod:`dressbot.robots.wam` — Barrett WAM 7-DOF (libbarrett DH table) with a four-finger gripper proxy.

Each module exposes a :class:`RobotDescription` (joint tables, limits, sites) and ``mjcf()`` returning a
stand-alone MJCF document whose root body is the robot's base frame.
"""

from dressbot.robots.description import ArmDescription, JointSpec, RobotDescription, get_robot, robot_names

__all__ = ["ArmDescription", "JointSpec", "RobotDescription", "get_robot", "robot_names"]

"""Child process of tests/ros/test_failures.py: connects to a served robot, commands it until the link
fails, then reports as JSON on stdout the error, how long detection took, how many commands were still
published, and the arm's speed half a (simulated) second later."""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np

from dressbot.core.errors import RobotConnectionError
from dressbot.ros.connect import connect


def main(master_uri: str, robot_name: str) -> int:
    robot = connect(robot_name, master_uri)
    import rospy

    if robot_name == "baxter":
        from baxter_core_msgs.msg import JointCommand as Cmd

        topic = "/robot/limb/left/joint_command"
    else:
        from wam_msgs.msg import RTJointVel as Cmd

        topic = "/wam/jnt_vel_cmd"
    count = [0]
    lock = threading.Lock()

    def cb(msg: object) -> None:
        with lock:
            count[0] += 1

    sub = rospy.Subscriber(topic, Cmd, cb, tcp_nodelay=True)
    while sub.get_num_connections() == 0:
        time.sleep(0.005)
    arm = robot.arm(next(iter(robot.arms)))
    qd = np.zeros(len(arm.joint_names))
    qd[0] = 0.3 if arm.q()[0] < 0 else -0.3
    for _ in range(10):
        arm.command_joint_velocities(qd)
        robot.step()
    print("commanding", flush=True)
    sys.stdin.readline()  # the test injects its fault, then says go
    t_fault, t_fault_ros = time.monotonic(), rospy.get_time()
    error, message = "", ""
    try:
        for _ in range(3000):
            arm.command_joint_velocities(qd)
            robot.step()
    except RobotConnectionError as exc:
        error, message = type(exc).__name__, str(exc)
    detected, detected_ros = time.monotonic() - t_fault, rospy.get_time() - t_fault_ros

    def wait_ros(duration_s: float) -> None:  # simulated time goes on peer to peer without a master
        t_end, wall_end = rospy.get_time() + duration_s, time.monotonic() + 10 * duration_s
        while rospy.get_time() < t_end and time.monotonic() < wall_end:
            time.sleep(0.005)

    wait_ros(0.05)
    with lock:
        n0 = count[0]
    wait_ros(0.5)
    with lock:
        n1 = count[0]
    speed = float(np.max(np.abs(arm._qd)))  # the raw state (the protocol methods raise the latched error)
    print(json.dumps({"error": error, "message": message, "detected_after_s": detected,
                      "detected_after_ros_s": detected_ros, "commands_after_failure": n1 - n0,
                      "max_speed_after_rad_s": speed}), flush=True)
    robot.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))

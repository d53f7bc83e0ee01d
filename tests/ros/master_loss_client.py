"""Child process of test_master_lost...: connects to a served Baxter, commands it until the master dies,
then reports (JSON on stdout) the error, whether anything was still published, and the arm's speed."""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np

from dressbot.core.errors import RobotConnectionError
from dressbot.ros.connect import connect


def main(master_uri: str) -> int:
    robot = connect("baxter", master_uri)
    import rospy
    from baxter_core_msgs.msg import JointCommand

    count = [0]
    lock = threading.Lock()

    def cb(msg: object) -> None:
        with lock:
            count[0] += 1

    sub = rospy.Subscriber("/robot/limb/left/joint_command", JointCommand, cb, tcp_nodelay=True)
    while sub.get_num_connections() == 0:
        time.sleep(0.005)
    arm = robot.arm("left")
    qd = np.zeros(7)
    qd[0] = 0.3
    for _ in range(10):
        arm.command_joint_velocities(qd)
        robot.step()
    print("commanding", flush=True)
    t_kill = time.monotonic()
    error, message = "", ""
    try:
        for _ in range(2000):
            arm.command_joint_velocities(qd)
            robot.step()
    except RobotConnectionError as exc:
        error, message = type(exc).__name__, str(exc)
    detected = time.monotonic() - t_kill
    time.sleep(0.05)
    with lock:
        n0 = count[0]
    time.sleep(0.4)
    with lock:
        n1 = count[0]
    speed = float(np.max(np.abs(arm._qd)))  # the raw state: the subscriber still receives it peer to peer
    print(json.dumps({"error": error, "message": message, "detected_after_s": detected,
                      "commands_after_failure": n1 - n0, "max_speed_after_rad_s": speed}), flush=True)
    robot.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))

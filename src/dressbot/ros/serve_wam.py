"""The served WAM: the topics and services of barrett-ros-pkg's ``wam_node`` on a simulated WAM.

===========================  =============================  ===========================================
name                         type                           behaviour
===========================  =============================  ===========================================
``wam/joint_states`` (pub)   ``sensor_msgs/JointState``     250 Hz; ``effort`` = joint-torque sensor
``wam/pose`` (pub)           ``geometry_msgs/PoseStamped``  250 Hz, tool plate in the base frame
``wam/jnt_vel_cmd`` (sub)    ``wam_msgs/RTJointVel``        real-time joint velocities, 0.3 s timeout
``wam/hold_joint_pos``       ``wam_srvs/Hold``              hold (true) the current joint positions
``wam/joint_move``           ``wam_srvs/JointMove``         move to joint positions (non-blocking)
``wam/go_home``              ``std_srvs/Empty``             move to the home position
``bhand/open_grasp``,        ``std_srvs/Empty``             open / close the BarrettHand's fingers
``bhand/close_grasp``
``bhand/joint_states`` (pub) ``sensor_msgs/JointState``     40 Hz: inner_f1..3, spread, outer_f1..3
===========================  =============================  ===========================================

The real-time velocity mode follows ``wam_node``: the first velocity message after a quiet period arms
velocity tracking (at zero velocity), later ones set the velocity; without a message for 0.3 s the WAM
holds its joint positions and the next message re-arms. A hold or a joint move takes the arm out of
velocity tracking, and (as in ``wam_node``) velocity messages are then ignored until the 0.3 s timeout
has passed without one. The hand reports finger closure: open 0, closed on nothing
:data:`FINGER_CLOSED_RAD`, stopped on an object or fabric :data:`FINGER_HOLDING_RAD`.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from dressbot.ros.serve_common import PositionGoal, apply_velocity
from dressbot.sim.interfaces import GraspStatus, Pose
from dressbot.sim.robot_base import COMMAND_TIMEOUT_S

log = logging.getLogger(__name__)

JOINT_STATE_PERIOD_S = 1.0 / 250.0
HAND_STATE_PERIOD_S = 1.0 / 40.0
#: joint speed of ``wam/joint_move`` and ``wam/go_home`` [rad/s] (libbarrett's default moveTo velocity)
MOVE_SPEED_RAD_S = 0.5
FINGER_CLOSED_RAD = 2.44
FINGER_HOLDING_RAD = 1.2


class WamEndpoints:
    """Topics and services of the served WAM (created by :class:`~dressbot.ros.serve.RosServer`)."""

    base_frame = "wam/base_link"

    def __init__(self, server: Any) -> None:
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Empty, EmptyResponse
        from wam_msgs.msg import RTJointVel
        from wam_srvs.srv import Hold, HoldResponse, JointMove, JointMoveResponse

        self.server = server
        self.world = server.world
        self.arm = server.robot.arm("arm")
        self.publishing = True
        self.timeout_s = COMMAND_TIMEOUT_S["wam"]
        self.last_message_s: float | None = None
        self.tracking_armed = False  # wam_node's jnt_vel_status
        self.tracking = False  # velocity messages drive the arm (False after a hold/move until re-armed)
        self.goal: PositionGoal | None = None
        self.hand_ack_due = False
        self._names = list(self.arm.joint_names)
        self._js = JointState(name=self._names)
        self._js_pub = server.publisher("wam/joint_states", JointState)
        self._pose = PoseStamped()
        self._pose.header.frame_id = self.base_frame
        self._pose_pub = server.publisher("wam/pose", PoseStamped)
        self._hand = JointState(name=["inner_f1", "inner_f2", "inner_f3", "spread", "outer_f1", "outer_f2", "outer_f3"])
        self._hand_pub = server.publisher("bhand/joint_states", JointState)
        self._js_every = max(1, int(round(JOINT_STATE_PERIOD_S / server.tick_s)))
        self._next_hand_s = 0.0
        server.subscriber("wam/jnt_vel_cmd", RTJointVel, self._on_velocity, command=True)

        def hold(req: Any) -> Any:
            with server.lock:
                self.arm.halt()  # hold (true) or idle (false): the simulated arm holds either way
                self.goal = None
                self.tracking = False
            return HoldResponse()

        def joint_move(req: Any) -> Any:
            with server.lock:
                if len(req.joints) != len(self._names):
                    log.warning("wam/joint_move: %d joints given, the WAM has %d", len(req.joints), len(self._names))
                    return None
                self._move_to(np.asarray(req.joints, dtype=float))
            return JointMoveResponse()

        def go_home(req: Any) -> Any:
            with server.lock:
                self._move_to(np.asarray(self.arm.description.home_rad, dtype=float))
            return EmptyResponse()

        def hand(close: bool) -> Any:
            def handler(req: Any) -> Any:
                with server.lock:
                    (self.arm.close_gripper if close else self.arm.open_gripper)()
                    self.hand_ack_due = True
                return EmptyResponse()
            return handler

        server.service("wam/hold_joint_pos", Hold, hold)
        server.service("wam/joint_move", JointMove, joint_move)
        server.service("wam/go_home", Empty, go_home)
        server.service("bhand/open_grasp", Empty, hand(False))
        server.service("bhand/close_grasp", Empty, hand(True))

    def _move_to(self, q_rad: np.ndarray) -> None:
        self.tracking = False
        if self.goal is None:
            self.goal = PositionGoal(self.arm, q_rad, MOVE_SPEED_RAD_S)
        else:
            self.goal.update(q_rad)

    def set_enabled(self, enabled: bool) -> None:
        """An e-stop (False): the arm holds and ``wam_node`` stops publishing; True: it is back."""
        self.arm.halt()
        self.goal = None
        self.tracking = self.tracking_armed = False
        self.last_message_s = None
        self.publishing = enabled

    def _on_velocity(self, msg: Any) -> None:
        with self.server.lock:
            if not self.publishing or len(msg.velocities) != len(self._names):
                return
            self.last_message_s = self.world.time_s
            if self.tracking_armed and self.tracking:
                v = np.asarray(msg.velocities, dtype=float)
                if np.all(np.isfinite(v)):
                    apply_velocity(self.arm, v)

    def before_step(self) -> None:
        t = self.world.time_s
        if self.last_message_s is not None and t - self.last_message_s < self.timeout_s:
            if not self.tracking_armed:  # rising edge: start tracking a zero velocity
                self.goal = None
                apply_velocity(self.arm, np.zeros(len(self._names)))
                self.tracking_armed = self.tracking = True
        elif self.tracking_armed:  # fell out of real time: hold the joint positions
            self.arm.halt()
            self.tracking_armed = self.tracking = False
        if self.goal is not None:
            self.goal.advance(self.server.tick_s)

    def after_step(self, stamp: Any, publish_joint_states: bool) -> None:
        if not self.publishing:
            return
        if self.server.ticks % self._js_every == 0:
            if publish_joint_states:
                self._publish_joint_states(stamp)
            self._publish_pose(stamp)
        t = self.world.time_s
        if self.hand_ack_due or t >= self._next_hand_s - 1e-9:
            self._publish_hand(stamp)
            self.hand_ack_due = False
            self._next_hand_s = t + HAND_STATE_PERIOD_S

    def _publish_joint_states(self, stamp: Any) -> None:
        js = self._js
        js.header.stamp = stamp
        js.position = [float(v) for v in self.arm.q()]
        js.velocity = [float(v) for v in self.arm.qd()]
        js.effort = [float(v) for v in self.server.joint_efforts("arm")]
        self._js_pub.publish(js)

    def _publish_pose(self, stamp: Any) -> None:
        from dressbot.ros.serve import pose_msg

        base = self.server.robot.base_pose()
        hand = self.arm.hand_pose()
        self._pose.header.stamp = stamp
        pose_msg(Pose(base.R.T @ (hand.p - base.p), base.R.T @ hand.R), self._pose.pose)
        self._pose_pub.publish(self._pose)

    def _publish_hand(self, stamp: Any) -> None:
        status = self.arm.grasp_status()
        inner = {GraspStatus.OPEN: 0.0, GraspStatus.HOLDING: FINGER_HOLDING_RAD,
                 GraspStatus.CLOSED_EMPTY: FINGER_CLOSED_RAD}[status]
        self._hand.header.stamp = stamp
        self._hand.position = [inner] * 3 + [0.0] + [inner / 3.0] * 3
        self._hand_pub.publish(self._hand)

"""The served Baxter: the topics of Rethink's SDK on a simulated Baxter.

==============================================  ===================================  ============
topic                                           type                                 rate
==============================================  ===================================  ============
``/robot/joint_states`` (pub)                    ``sensor_msgs/JointState``           100 Hz
``/robot/limb/<side>/endpoint_state`` (pub)      ``baxter_core_msgs/EndpointState``   100 Hz
``/robot/state`` (pub)                           ``baxter_core_msgs/AssemblyState``   20 Hz
``/robot/end_effector/<side>_gripper/state``     ``baxter_core_msgs/EndEffectorState`` 100 Hz
``/robot/end_effector/<side>_gripper/properties`` ``EndEffectorProperties`` (latched)
``/robot/limb/<side>/joint_command`` (sub)       ``baxter_core_msgs/JointCommand``    client's
``/robot/limb/<side>/joint_command_timeout``     ``std_msgs/Float64`` (sub)
``/robot/set_super_enable`` (sub)                ``std_msgs/Bool``
``/robot/end_effector/<side>_gripper/command``   ``baxter_core_msgs/EndEffectorCommand`` (sub)
==============================================  ===================================  ============

Behaviour as the SDK documents it: commands are ignored while the robot is disabled; a limb that gets no
joint command for its timeout (0.2 s by default) holds its position; VELOCITY_MODE commands drive the
arm's velocity interface (as :class:`~dressbot.sim.robot.MujocoRobot` does in process), POSITION_MODE
moves to the commanded angles at 0.3 of the joint speed limits (the SDK's default speed ratio). The
endpoint state is in the ``base`` frame; its wrench is the simulated arm's own estimate.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from dressbot.ros.serve_common import PositionGoal, apply_velocity
from dressbot.sim.interfaces import GraspStatus, Pose
from dressbot.sim.robot_base import COMMAND_TIMEOUT_S

log = logging.getLogger(__name__)

#: Baxter's default joint position speed ratio (fraction of the joint speed limits in POSITION_MODE)
POSITION_SPEED_RATIO = 0.3
#: the hardware id the served electric grippers report (any id a client reads from ``properties``)
GRIPPER_ID = 65538
STATE_PERIOD_S = 0.05
SENSOR_PERIOD_S = 0.01


class BaxterEndpoints:
    """Topics of the served Baxter (created by :class:`~dressbot.ros.serve.RosServer`)."""

    base_frame = "base"

    def __init__(self, server: Any) -> None:
        from baxter_core_msgs.msg import (
            AssemblyState,
            EndEffectorCommand,
            EndEffectorProperties,
            EndEffectorState,
            EndpointState,
            JointCommand,
        )
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool, Float64

        self.server = server
        self.robot = server.robot
        self.world = server.world
        self.enabled = bool(server.config.enabled)
        self.publishing = True  # a disabled Baxter still publishes its state
        self.sides = list(self.robot.arms)
        self.timeout_s = dict.fromkeys(self.sides, COMMAND_TIMEOUT_S["baxter"])
        self.last_command_s: dict[str, float | None] = dict.fromkeys(self.sides)
        self.goals: dict[str, PositionGoal | None] = dict.fromkeys(self.sides)
        self.gripper_echo = {s: ("", "", 0) for s in self.sides}
        self.gripper_ack_due = dict.fromkeys(self.sides, False)
        self.ignored_commands = 0
        self._sensor_every = max(1, int(round(SENSOR_PERIOD_S / server.tick_s)))
        self._state_every = max(1, int(round(STATE_PERIOD_S / server.tick_s)))
        self._JointCommand = JointCommand
        self._names = {s: list(self.robot.arm(s).joint_names) for s in self.sides}
        self._index = {s: {n: i for i, n in enumerate(self._names[s])} for s in self.sides}
        self._js = JointState()
        self._js.name = [n for s in self.sides for n in self._names[s]]
        self._js_pub = server.publisher("/robot/joint_states", JointState)
        self._ep_msg = {s: EndpointState() for s in self.sides}
        for s in self.sides:
            self._ep_msg[s].header.frame_id = self.base_frame
        self._ep_pub = {s: server.publisher(f"/robot/limb/{s}/endpoint_state", EndpointState) for s in self.sides}
        self._state_msg = AssemblyState()
        self._state_pub = server.publisher("/robot/state", AssemblyState, queue_size=2)
        self._grip_msg = {s: EndEffectorState(id=GRIPPER_ID) for s in self.sides}
        self._grip_pub = {s: server.publisher(f"/robot/end_effector/{s}_gripper/state", EndEffectorState)
                          for s in self.sides}
        for s in self.sides:
            props = server.publisher(f"/robot/end_effector/{s}_gripper/properties", EndEffectorProperties,
                                     queue_size=1, latch=True)
            props.publish(EndEffectorProperties(
                id=GRIPPER_ID, ui_type=EndEffectorProperties.ELECTRIC_GRIPPER, manufacturer="dressbot",
                product="simulated electric gripper", has_calibration=False, controls_grip=True,
                senses_grip=True, reverses_grip=False, controls_force=False, senses_force=False,
                controls_position=False, senses_position=True, properties="{}"))
            server.subscriber(f"/robot/limb/{s}/joint_command", JointCommand,
                              lambda msg, side=s: self._on_joint_command(side, msg), command=True)
            server.subscriber(f"/robot/limb/{s}/joint_command_timeout", Float64,
                              lambda msg, side=s: self._on_timeout(side, msg))
            server.subscriber(f"/robot/end_effector/{s}_gripper/command", EndEffectorCommand,
                              lambda msg, side=s: self._on_gripper(side, msg))
        server.subscriber("/robot/set_super_enable", Bool, lambda msg: self.server.set_enabled(bool(msg.data)))
        self._publish_state(None)

    # -- enable ------------------------------------------------------------------------------------------
    def set_enabled(self, enabled: bool) -> None:
        if not enabled:
            for s in self.sides:
                self.robot.arm(s).halt()
                self.goals[s] = None
                self.last_command_s[s] = None
        changed = enabled != self.enabled
        self.enabled = enabled
        if changed:
            log.info("robot %s", "enabled" if enabled else "disabled")
            self._publish_state(None)

    # -- subscriptions -----------------------------------------------------------------------------------
    def _on_timeout(self, side: str, msg: Any) -> None:
        with self.server.lock:
            if np.isfinite(msg.data) and msg.data > 0:
                self.timeout_s[side] = float(msg.data)
                self.robot.arm(side).command_timeout_s = float(msg.data)

    def _command_vector(self, side: str, msg: Any) -> np.ndarray | None:
        if len(msg.names) != len(msg.command) or not msg.names:
            return None
        index = self._index[side]
        if any(n not in index for n in msg.names) or len(set(msg.names)) != len(index):
            return None
        v = np.empty(len(index))
        for n, c in zip(msg.names, msg.command, strict=True):
            v[index[n]] = c
        return v if np.all(np.isfinite(v)) else None

    def _on_joint_command(self, side: str, msg: Any) -> None:
        with self.server.lock:
            if not self.enabled:
                self.ignored_commands += 1
                return
            v = self._command_vector(side, msg)
            if v is None:
                self.ignored_commands += 1
                log.warning("%s joint command ignored: names must be the limb's 7 joints, values finite", side)
                return
            arm = self.robot.arm(side)
            if msg.mode == self._JointCommand.VELOCITY_MODE:
                self.goals[side] = None
                apply_velocity(arm, v)
            elif msg.mode == self._JointCommand.POSITION_MODE:
                goal = self.goals[side]
                if goal is None:
                    self.goals[side] = PositionGoal(arm, v, POSITION_SPEED_RATIO * arm.limits.velocity_rad_s)
                else:
                    goal.update(v)
            else:
                self.ignored_commands += 1
                log.warning("%s joint command mode %d is not served (position 1, velocity 2)", side, msg.mode)
                return
            self.last_command_s[side] = self.world.time_s

    def _on_gripper(self, side: str, msg: Any) -> None:
        with self.server.lock:
            arm = self.robot.arm(side)
            if msg.command == "grip":
                arm.close_gripper()
            elif msg.command == "release":
                arm.open_gripper()
            elif msg.command == "go":
                import json

                try:
                    pos = float(json.loads(msg.args or "{}").get("position", 100.0))
                except (ValueError, TypeError, AttributeError):
                    pos = 100.0
                (arm.close_gripper if pos < 50.0 else arm.open_gripper)()
            self.gripper_echo[side] = (msg.command, msg.sender, int(msg.sequence))
            self.gripper_ack_due[side] = True  # acknowledged after the next step, when its effect is seen

    # -- the loop ----------------------------------------------------------------------------------------
    def before_step(self) -> None:
        t = self.world.time_s
        for s in self.sides:
            last = self.last_command_s[s]
            if last is not None and t - last >= self.timeout_s[s] - 1e-9:
                # the joint command timed out: hold position (in position mode the servos already hold
                # the goal; in velocity mode, where the arm is now)
                if self.goals[s] is None:
                    self.robot.arm(s).halt()
                else:
                    apply_velocity(self.robot.arm(s), np.zeros(len(self._names[s])))
                self.goals[s] = None
                self.last_command_s[s] = None
            goal = self.goals[s]
            if goal is not None:
                goal.advance(self.server.tick_s)

    def after_step(self, stamp: Any, publish_joint_states: bool) -> None:
        k = self.server.ticks
        if k % self._sensor_every == 0:
            if publish_joint_states:
                self._publish_joint_states(stamp)
            self._publish_endpoints(stamp)
        for s in self.sides:
            if self.gripper_ack_due[s] or k % self._sensor_every == 0:
                self._publish_gripper(s, stamp)
                self.gripper_ack_due[s] = False
        if k % self._state_every == 0:
            self._publish_state(stamp)

    def _publish_joint_states(self, stamp: Any) -> None:
        js = self._js
        js.header.stamp = stamp
        js.position = [float(v) for s in self.sides for v in self.robot.arm(s).q()]
        js.velocity = [float(v) for s in self.sides for v in self.robot.arm(s).qd()]
        js.effort = [float(v) for s in self.sides for v in self.server.joint_efforts(s)]
        self._js_pub.publish(js)

    def _publish_endpoints(self, stamp: Any) -> None:
        from dressbot.ros.serve import pose_msg

        base = self.robot.base_pose()
        Rt = base.R.T
        for s in self.sides:
            arm = self.robot.arm(s)
            msg = self._ep_msg[s]
            msg.header.stamp = stamp
            tip = arm.tip_pose()
            pose_msg(Pose(Rt @ (tip.p - base.p), Rt @ tip.R), msg.pose)
            twist = arm.jacobian() @ arm.qd()
            w = arm.estimated_wrench()
            lin, ang, f, tq = Rt @ twist[:3], Rt @ twist[3:], Rt @ w[:3], Rt @ w[3:]
            msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(v) for v in lin)
            msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = (float(v) for v in ang)
            msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in f)
            msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in tq)
            self._ep_pub[s].publish(msg)

    def _publish_gripper(self, side: str, stamp: Any) -> None:
        msg = self._grip_msg[side]
        status = self.robot.arm(side).grasp_status()
        msg.timestamp = stamp
        msg.enabled = msg.calibrated = msg.ready = 1
        msg.moving = msg.error = msg.reverse = 0
        msg.gripping = int(status is GraspStatus.HOLDING)
        msg.missed = int(status is GraspStatus.CLOSED_EMPTY)
        msg.position = {GraspStatus.OPEN: 100.0, GraspStatus.HOLDING: 20.0, GraspStatus.CLOSED_EMPTY: 0.0}[status]
        msg.force = 30.0 if status is GraspStatus.HOLDING else 0.0
        msg.state = "{}"
        msg.command, msg.command_sender, msg.command_sequence = self.gripper_echo[side]
        self._grip_pub[side].publish(msg)

    def _publish_state(self, stamp: Any) -> None:
        m = self._state_msg
        m.enabled = m.ready = self.enabled
        m.stopped = m.error = False
        m.estop_button = m.ESTOP_BUTTON_UNPRESSED
        m.estop_source = m.ESTOP_SOURCE_NONE
        self._state_pub.publish(m)

"""The robot protocol on a Rethink Baxter, over the topics of its SDK (``baxter_core_msgs``).

* state: ``/robot/joint_states`` (both limbs, names ``left_s0`` ... ``right_w2``); the wrench is the
  robot's own end-point estimate, ``/robot/limb/<side>/endpoint_state`` (base frame, turned into the
  world frame here);
* commands: ``/robot/limb/<side>/joint_command`` in VELOCITY_MODE, re-sent at 100 Hz while active; a
  hold is one POSITION_MODE command at the current joint angles (what the SDK's
  ``exit_control_mode`` does); the robot's ``joint_command_timeout`` is set to ours (0.2 s);
* enable: ``/robot/set_super_enable`` and ``/robot/state`` (a robot that becomes disabled — e-stop,
  another node — is a failure);
* grippers: ``/robot/end_effector/<side>_gripper/command`` (``grip``/``release``), acknowledged through
  the ``command_sequence`` echoed in ``.../state``; ``gripping`` is HOLDING, ``missed`` CLOSED_EMPTY.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dressbot.control.safety import SafetyConfig
from dressbot.core.errors import RobotConnectionError
from dressbot.ros.messages import ensure_messages
from dressbot.ros.robot import REPLY_TIMEOUT_S, RosArm, RosRobot
from dressbot.sim.interfaces import GraspStatus
from dressbot.sim.robot_base import CONTROL_PERIOD_S

#: the gripper id used until the robot's ``properties`` topic says otherwise
DEFAULT_GRIPPER_ID = 65538


class RosBaxter(RosRobot):
    """Baxter over ROS (the rospy node must be initialised; :func:`dressbot.ros.connect` does it).

    Args:
        base_pos, base_yaw_rad: pose of Baxter's ``base`` frame in the world [m, rad].
        control_period_s: period of :meth:`step` [s].
        safety: dressbot's safety limits.
        enable: enable the robot now (restored on :meth:`close` if it was disabled).
        master_uri: the master the watchdog probes (None: no master watchdog).
        timeout_s: longest wait for the first joint states and for the enable [s].
    """

    state_topic = "/robot/joint_states"
    state_period_s = 0.01

    def __init__(self, base_pos: ArrayLike = (0.0, 0.0, 0.0), base_yaw_rad: float = 0.0,
                 control_period_s: float = CONTROL_PERIOD_S, safety: SafetyConfig | None = None,
                 enable: bool = True, master_uri: str | None = None, timeout_s: float = REPLY_TIMEOUT_S) -> None:
        ensure_messages()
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

        super().__init__("baxter", base_pos, base_yaw_rad, control_period_s, safety)
        self._JointCommand = JointCommand
        self._EndEffectorCommand = EndEffectorCommand
        self._enabled: bool | None = None
        self._was_enabled: bool | None = None
        self._expect_enabled = False
        self._grip_state: dict[str, Any] = {}
        self._grip_id = dict.fromkeys(self.arms, DEFAULT_GRIPPER_ID)
        self._grip_seq = 0
        self._grip_sender = f"dressbot-{os.getpid()}-{id(self):x}"
        self._grip_cond = threading.Condition()
        self._index: dict[str, dict[str, int]] = {}
        self._cmd_msg = {}
        self._cmd_pub = {}
        self._grip_pub = {}
        for side, arm in self.arms.items():
            self._cmd_pub[side] = self._publisher(f"/robot/limb/{side}/joint_command", JointCommand)
            self._cmd_msg[side] = JointCommand(mode=JointCommand.VELOCITY_MODE, names=list(arm.joint_names))
            timeout_pub = self._publisher(f"/robot/limb/{side}/joint_command_timeout", Float64, latch=True)
            timeout_pub.publish(Float64(self.command_timeout_s))
            self._grip_pub[side] = self._publisher(f"/robot/end_effector/{side}_gripper/command", EndEffectorCommand)
            self._subscriber(f"/robot/limb/{side}/endpoint_state", EndpointState,
                             self._callback(self._on_endpoint, side))
            self._subscriber(f"/robot/end_effector/{side}_gripper/state", EndEffectorState,
                             self._callback(self._on_gripper_state, side))
            self._subscriber(f"/robot/end_effector/{side}_gripper/properties", EndEffectorProperties,
                             self._callback(self._on_gripper_properties, side))
        self._enable_pub = self._publisher("/robot/set_super_enable", Bool)
        self._state_cond_enable = threading.Condition()
        self._subscriber("/robot/state", AssemblyState, self._on_robot_state)
        self._subscriber(self.state_topic, JointState, self._on_joint_states)
        self.wait_for_state(timeout_s)
        self.wait_for_subscribers(list(self._cmd_pub.values()) + list(self._grip_pub.values()), timeout_s)
        self._wait_enable_known(timeout_s)
        deadline = time.monotonic() + timeout_s
        with self._grip_cond:
            while any(side not in self._grip_state for side in self.arms):
                if time.monotonic() > deadline:
                    missing = [s for s in self.arms if s not in self._grip_state]
                    raise RobotConnectionError(f"no state from the {', '.join(missing)} gripper(s) "
                                               "(/robot/end_effector/<side>_gripper/state)")
                self._grip_cond.wait(0.01)
        self._was_enabled = self._enabled
        if enable:
            self.enable(timeout_s)
        self._start_threads(master_uri)

    @staticmethod
    def _callback(fn: Callable[[str, Any], None], side: str) -> Callable[[Any], None]:
        return lambda msg: fn(side, msg)

    def _on_gripper_properties(self, side: str, msg: Any) -> None:
        self._grip_id[side] = int(msg.id)

    # -- enable ------------------------------------------------------------------------------------------
    def _on_robot_state(self, msg: Any) -> None:
        with self._state_cond_enable:
            self._enabled = bool(msg.enabled) and not bool(msg.stopped)
            self._state_cond_enable.notify_all()
        if self._expect_enabled and not self._enabled:
            reason = "e-stop" if msg.stopped else "disabled"
            self._fail(RobotConnectionError(f"the Baxter was {reason} (/robot/state)",
                                            hint="release the e-stop / re-enable, then reconnect"))

    def _wait_enable_known(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        with self._state_cond_enable:
            while self._enabled is None:
                if time.monotonic() > deadline:
                    raise RobotConnectionError("no /robot/state from the Baxter",
                                               hint="is the robot (or `dressbot ros serve --robot baxter`) running?")
                self._state_cond_enable.wait(0.05)

    def enable(self, timeout_s: float = REPLY_TIMEOUT_S) -> None:
        """Enable the robot (``/robot/set_super_enable``) and wait until ``/robot/state`` says so."""
        from std_msgs.msg import Bool

        deadline = time.monotonic() + timeout_s
        with self._state_cond_enable:
            while not self._enabled:
                self._enable_pub.publish(Bool(True))
                if time.monotonic() > deadline:
                    raise RobotConnectionError(f"the Baxter did not enable within {timeout_s:.0f} s",
                                               hint="check the e-stop and the robot's state (`rostopic echo "
                                                    "/robot/state`)")
                self._state_cond_enable.wait(0.1)
        self._expect_enabled = True

    def disable(self) -> None:
        """Disable the robot (the arms stop being driven)."""
        from std_msgs.msg import Bool

        self._expect_enabled = False
        self._enable_pub.publish(Bool(False))

    def _on_close(self) -> None:
        if self._was_enabled is False and self._failure is None:
            self.disable()  # leave the robot as we found it (the SDK examples do the same)
        self._expect_enabled = False

    # -- state -------------------------------------------------------------------------------------------
    def _on_joint_states(self, msg: Any) -> None:
        if not self._index:
            idx = {n: i for i, n in enumerate(msg.name)}
            if not all(n in idx for a in self.arms.values() for n in a.joint_names):
                return
            self._index = {s: idx for s in self.arms}
            self._cols = {s: [idx[n] for n in a.joint_names] for s, a in self.arms.items()}
        stamp = msg.header.stamp.to_sec()
        pos = np.asarray(msg.position, dtype=float)
        vel = np.asarray(msg.velocity, dtype=float) if len(msg.velocity) == len(msg.position) else np.zeros(len(pos))
        with self._state_cond:
            for s, arm in self.arms.items():
                cols = self._cols[s]
                arm._set_state(stamp, pos[cols], vel[cols])
            self._state_cond.notify_all()

    def _on_endpoint(self, side: str, msg: Any) -> None:
        f, t = msg.wrench.force, msg.wrench.torque
        with self._state_lock:
            self.arms[side]._wrench_base = np.array([f.x, f.y, f.z, t.x, t.y, t.z])

    # -- commands ----------------------------------------------------------------------------------------
    def _send_velocity(self, arm: RosArm, qd: np.ndarray) -> None:
        msg = self._cmd_msg[arm.name]
        msg.mode = self._JointCommand.VELOCITY_MODE
        msg.command = [float(v) for v in qd]
        self._cmd_pub[arm.name].publish(msg)

    def _send_hold(self, arm: RosArm) -> None:
        # the SDK's exit_control_mode: one position command at the current angles
        with self._state_lock:
            q = arm._q.copy()
        msg = self._cmd_msg[arm.name]
        msg.mode = self._JointCommand.POSITION_MODE
        msg.command = [float(v) for v in q]
        self._cmd_pub[arm.name].publish(msg)

    def _command_publishers(self, arm: RosArm) -> list[Any]:
        return [self._cmd_pub[arm.name]]

    # -- grippers ----------------------------------------------------------------------------------------
    def _on_gripper_state(self, side: str, msg: Any) -> None:
        with self._grip_cond:
            self._grip_state[side] = msg
            self._grip_cond.notify_all()

    def _gripper(self, arm: RosArm, close: bool) -> None:
        with self._grip_cond:
            self._grip_seq += 1
            seq = self._grip_seq
        cmd = self._EndEffectorCommand(id=self._grip_id[arm.name], command="grip" if close else "release",
                                       args="{}", sender=self._grip_sender, sequence=seq)
        self._grip_pub[arm.name].publish(cmd)
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        with self._grip_cond:
            while True:
                st = self._grip_state.get(arm.name)
                if st is not None and st.command_sender == self._grip_sender and st.command_sequence >= seq:
                    return
                if time.monotonic() > deadline:
                    self._fail(RobotConnectionError(f"the {arm.name} gripper did not acknowledge "
                                                    f"'{cmd.command}' within {REPLY_TIMEOUT_S:.0f} s"))
                    self._check()
                self._grip_cond.wait(0.01)

    def _grasp_status(self, arm: RosArm) -> GraspStatus:
        with self._grip_cond:
            st = self._grip_state.get(arm.name)
        if st is None:
            raise RobotConnectionError(f"no state from the {arm.name} gripper "
                                       f"(/robot/end_effector/{arm.name}_gripper/state)")
        if st.gripping == 1:
            return GraspStatus.HOLDING
        if st.missed == 1:
            return GraspStatus.CLOSED_EMPTY
        return GraspStatus.OPEN

"""The robot protocol on a Barrett WAM with a BarrettHand, over barrett-ros-pkg's ``wam_node``.

* state: ``wam/joint_states`` (250 Hz; position, velocity, effort). The WAM has no wrench topic without
  a force/torque sensor: the wrench is estimated from the joint efforts through the damped
  pseudo-inverse of ``J^T`` with the shared :class:`~dressbot.control.wrench.WrenchEstimator` (no noise
  added: the efforts are measurements), at the Jacobian of each message's joint angles;
* commands: ``wam/jnt_vel_cmd`` (``wam_msgs/RTJointVel``), re-sent at 100 Hz while active (``wam_node``
  holds after 0.3 s without one); a hold is a zero velocity plus ``wam/hold_joint_pos`` (true). As
  ``wam_node`` leaves velocity tracking after a hold until 0.3 s pass without a velocity message, a
  command issued sooner after a hold is kept back (the arm holds) until that gap has passed;
* hand: ``bhand/close_grasp`` / ``bhand/open_grasp`` services; the grasp status is read from the
  finger closure in ``bhand/joint_states`` (fingers stopped before full closure: holding).

On a real WAM ``effort`` is the commanded torque, gravity compensation included: call
:meth:`RosWam.tare_efforts` with the arm still and unloaded at the working pose (see ``docs/ros.md``).
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from dressbot.control.safety import SafetyConfig
from dressbot.control.wrench import WrenchEstimator, WrenchEstimatorConfig
from dressbot.core.errors import RobotConnectionError
from dressbot.core.rng import substream
from dressbot.ros.messages import ensure_messages
from dressbot.ros.robot import REPLY_TIMEOUT_S, RosArm, RosRobot
from dressbot.sim.interfaces import GraspStatus
from dressbot.sim.robot_base import CONTROL_PERIOD_S

#: wam_node's real-time message timeout [s]
RT_TIMEOUT_S = 0.3
#: mean inner-finger angle [rad] below which the hand is open, and above which it closed on nothing
FINGER_OPEN_RAD = 0.2
FINGER_CLOSED_RAD = 2.2
#: two successive finger readings closer than this mean the fingers stopped [rad]
FINGER_SETTLED_RAD = 0.01


class RosWam(RosRobot):
    """The WAM over ROS (the rospy node must be initialised; :func:`dressbot.ros.connect` does it).

    Args:
        base_pos, base_yaw_rad: pose of the WAM's base frame in the world [m, rad].
        control_period_s: period of :meth:`step` [s].
        safety: dressbot's safety limits.
        wrench: the estimator's filters (its ``torque_noise_nm`` is ignored: efforts are measured).
        master_uri: the master the watchdog probes (None: no master watchdog).
        timeout_s: longest wait for the first joint states [s].
    """

    state_topic = "wam/joint_states"
    state_period_s = 1.0 / 250.0

    def __init__(self, base_pos: ArrayLike = (0.0, 0.0, 0.0), base_yaw_rad: float = 0.0,
                 control_period_s: float = CONTROL_PERIOD_S, safety: SafetyConfig | None = None,
                 wrench: WrenchEstimatorConfig | None = None, master_uri: str | None = None,
                 timeout_s: float = REPLY_TIMEOUT_S) -> None:
        ensure_messages()
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Empty
        from wam_msgs.msg import RTJointVel
        from wam_srvs.srv import Hold

        super().__init__("wam", base_pos, base_yaw_rad, control_period_s, safety)
        cfg = wrench or WrenchEstimatorConfig()
        self.wrench_config = WrenchEstimatorConfig(
            torque_noise_nm=0.0, deadband_n=cfg.deadband_n, median_window=cfg.median_window, damping=cfg.damping,
            damping_sigma=cfg.damping_sigma, rate_hz=cfg.rate_hz)
        self._estimator = WrenchEstimator(self.wrench_config, substream(0, "ros/wam"))
        self._effort_bias = np.zeros(len(self.arms["arm"].joint_names))
        self._tare: list[np.ndarray] | None = None
        self._RTJointVel = RTJointVel
        self._vel_pub = self._publisher("wam/jnt_vel_cmd", RTJointVel)
        self._last_velocity_publish = -math.inf
        self._held_at: float | None = None  # ROS time of the last hold; velocity tracking re-arms later
        self._hold_request = threading.Event()
        self._hand_cond = threading.Condition()
        self._hand: tuple[float, float] | None = None  # (stamp, mean inner finger angle)
        self._Hold = Hold
        self._srv = {name: self._rospy.ServiceProxy(name, srv_type, persistent=False)
                     for name, srv_type in (("wam/hold_joint_pos", Hold), ("bhand/open_grasp", Empty),
                                            ("bhand/close_grasp", Empty))}
        self._subscriber("bhand/joint_states", JointState, self._on_hand)
        self._subscriber(self.state_topic, JointState, self._on_joint_states)
        self.wait_for_state(timeout_s)
        self.wait_for_subscribers([self._vel_pub], timeout_s)
        for name in self._srv:
            try:
                self._rospy.wait_for_service(name, timeout=timeout_s)
            except self._rospy.ROSException:
                raise RobotConnectionError(f"the WAM offers no {name} service", hint="is wam_node running?") from None
        deadline = time.monotonic() + timeout_s
        with self._hand_cond:
            while self._hand is None:
                if time.monotonic() > deadline:
                    raise RobotConnectionError("no bhand/joint_states from the BarrettHand",
                                               hint="dressbot drives a WAM with its BarrettHand: is it initialised?")
                self._hand_cond.wait(0.01)
        self._start_threads(master_uri)
        holder = threading.Thread(target=self._holder, name="dressbot-wam-hold", daemon=True)
        holder.start()
        self._threads.append(holder)

    # -- state -------------------------------------------------------------------------------------------
    def _on_joint_states(self, msg: Any) -> None:
        arm = self.arms["arm"]
        n = len(arm.joint_names)
        if len(msg.position) != n:
            return
        q = np.asarray(msg.position, dtype=float)
        qd = np.asarray(msg.velocity, dtype=float) if len(msg.velocity) == n else np.zeros(n)
        tau = np.asarray(msg.effort, dtype=float) if len(msg.effort) == n else np.zeros(n)
        if self._tare is not None:
            self._tare.append(tau)
        _, J_b = self._kinematics_at("arm", q)
        with self._state_cond:
            # seed 000's estimate: F = (J J^T + damping)^-1 J tau_ext, in the base frame
            self._estimator.update(J_b, tau - self._effort_bias)
            arm._wrench_base = self._estimator.wrench.copy()
            arm._set_state(msg.header.stamp.to_sec(), q, qd)
            self._state_cond.notify_all()

    def tare_efforts(self, n_samples: int = 50, timeout_s: float = REPLY_TIMEOUT_S) -> np.ndarray:
        """Average ``n_samples`` joint efforts (arm still, nothing held) and subtract them from now on;
        returns the bias (7,) [N m]. Needed on a real WAM, whose efforts include gravity compensation."""
        self._tare = []
        deadline = time.monotonic() + timeout_s
        while len(self._tare) < n_samples:
            if time.monotonic() > deadline:
                self._tare = None
                raise RobotConnectionError(f"tare: fewer than {n_samples} joint states in {timeout_s:.0f} s")
            time.sleep(0.01)
        samples, self._tare = self._tare, None
        self._effort_bias = np.mean(samples[:n_samples], axis=0)
        with self._state_lock:
            self._estimator.reset()
        return self._effort_bias.copy()

    def _on_hand(self, msg: Any) -> None:
        if len(msg.position) < 3:
            return
        with self._hand_cond:
            self._hand = (msg.header.stamp.to_sec(), float(np.mean(msg.position[:3])))
            self._hand_cond.notify_all()

    # -- commands ----------------------------------------------------------------------------------------
    def _send_velocity(self, arm: RosArm, qd: np.ndarray) -> None:
        now = self.now()
        if self._held_at is not None:
            # wam_node tracks velocities again only after RT_TIMEOUT_S without a velocity message
            if now - self._last_velocity_publish <= RT_TIMEOUT_S + 2 * self.control_period_s:
                return
            self._held_at = None
        self._vel_pub.publish(self._RTJointVel(velocities=[float(v) for v in qd]))
        self._last_velocity_publish = now

    def _send_hold(self, arm: RosArm) -> None:
        # a zero velocity now, then wam/hold_joint_pos from the hold thread (a service call takes a few
        # milliseconds, which halt() should not wait for)
        if self._held_at is None:
            self._vel_pub.publish(self._RTJointVel(velocities=[0.0] * len(arm.joint_names)))
            self._last_velocity_publish = self.now()
        self._held_at = self.now()
        self._hold_request.set()

    def _holder(self) -> None:
        while not self._stop.is_set():
            if not self._hold_request.wait(0.05):
                continue
            self._hold_request.clear()
            try:
                self._srv["wam/hold_joint_pos"](True)
            except (self._rospy.ServiceException, self._rospy.ROSException) as exc:
                if self._failure is None:
                    self._fail(RobotConnectionError(f"wam/hold_joint_pos failed: {exc}"))

    def _command_publishers(self, arm: RosArm) -> list[Any]:
        return [self._vel_pub]

    # -- hand --------------------------------------------------------------------------------------------
    def _gripper(self, arm: RosArm, close: bool) -> None:
        name = "bhand/close_grasp" if close else "bhand/open_grasp"
        try:
            self._srv[name]()
        except (self._rospy.ServiceException, self._rospy.ROSException) as exc:
            self._fail(RobotConnectionError(f"{name} failed: {exc}"))
            self._check()
        t1 = self.now()
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        seen: list[tuple[float, float]] = []
        with self._hand_cond:  # the fingers have moved: two hand states after the call agree
            while True:
                hand = self._hand
                if hand is not None and hand[0] > t1 and (not seen or seen[-1][0] < hand[0]):
                    seen.append(hand)
                    if len(seen) >= 2 and abs(seen[-1][1] - seen[-2][1]) < FINGER_SETTLED_RAD:
                        return
                if time.monotonic() > deadline:
                    self._fail(RobotConnectionError(f"the BarrettHand did not settle after {name} within "
                                                    f"{REPLY_TIMEOUT_S:.0f} s (bhand/joint_states)"))
                    self._check()
                self._hand_cond.wait(0.01)

    def _grasp_status(self, arm: RosArm) -> GraspStatus:
        with self._hand_cond:
            hand = self._hand
        if hand is None:
            raise RobotConnectionError("no state from the BarrettHand (bhand/joint_states)")
        closure = hand[1]
        if closure < FINGER_OPEN_RAD:
            return GraspStatus.OPEN
        return GraspStatus.CLOSED_EMPTY if closure > FINGER_CLOSED_RAD else GraspStatus.HOLDING

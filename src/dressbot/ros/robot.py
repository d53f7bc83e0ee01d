"""What the ROS adapters of Baxter and the WAM share: state, clock, command re-sending, failure handling.

:class:`RosRobot` implements :class:`~dressbot.sim.interfaces.Robot` over a rospy node; its subclasses
(:class:`~dressbot.ros.baxter.RosBaxter`, :class:`~dressbot.ros.wam.RosWam`) supply the topics.

* **State**: the arms' joint states arrive on a subscriber thread; :meth:`RosArm.joint_state` returns
  the latest one. Poses and Jacobians come from the robot's own kinematic model
  (:class:`~dressbot.robots.model.RobotKinematics`) at that state, placed at the configured base pose.
* **Commands** pass dressbot's :class:`~dressbot.control.safety.SafetyMonitor` first, are published at
  once and re-sent by a sender thread at :data:`RESEND_HZ` while active. A command is active until the
  next one, :meth:`RosArm.halt`, or :attr:`RosRobot.command_timeout_s` (ROS time) without a new command;
  then the adapter commands a hold and stops sending (the protocol's command timeout: not an error).
* **Time**: :meth:`RosRobot.now` is ROS time (simulated time when ``/use_sim_time`` is set, as with
  ``dressbot ros serve``); :meth:`RosRobot.step` sleeps to the next control tick on that clock and then
  waits for a joint state of that instant.
* **Failures** latch, stop every command (one hold command is sent, then nothing) and raise
  :class:`~dressbot.core.errors.RobotConnectionError` from the next protocol call: no joint state for
  :data:`STALE_PERIODS` control periods, the master not answering, the robot disabled, joint commands
  reaching no subscriber (or not re-sent) within the robot's command timeout, the ROS clock stopped.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.safety import SafetyConfig, SafetyMonitor
from dressbot.core.checks import check_array
from dressbot.core.errors import InputError, RobotConnectionError
from dressbot.core.transforms import rot_z
from dressbot.robots.description import ArmDescription
from dressbot.sim.interfaces import GraspStatus, JointLimits, JointState, Pose
from dressbot.sim.robot_base import CONTROL_PERIOD_S, RobotBase

log = logging.getLogger(__name__)
F64 = NDArray[np.float64]

#: the command re-send rate [Hz] (Baxter's SDK rate; well above its 5 Hz minimum)
RESEND_HZ = 100.0
#: joint states older than this many control periods are stale
STALE_PERIODS = 3
#: how often the watchdog asks the master whether it is alive [s]
MASTER_CHECK_PERIOD_S = 0.5
#: with simulated time: ROS time not advancing for this long (wall clock) means the simulator stopped [s]
CLOCK_TIMEOUT_S = 2.0
#: longest wait for a robot's answer (first joint states, enable, gripper) [s, wall clock]
REPLY_TIMEOUT_S = 5.0


def use_sim_time() -> bool:
    import rospy

    return bool(rospy.rostime.is_wallclock() is False)


class RosArm:
    """One arm of a :class:`RosRobot` (implements :class:`~dressbot.sim.interfaces.Arm`)."""

    def __init__(self, robot: RosRobot, desc: ArmDescription) -> None:
        self._robot = robot
        self.description = desc
        self.name = desc.name
        self.joint_names = desc.joint_names
        n = len(desc.joints)
        self.limits = JointLimits(np.array([j.lower_rad for j in desc.joints]),
                                  np.array([j.upper_rad for j in desc.joints]),
                                  np.array([j.velocity_limit_rad_s for j in desc.joints]))
        self._q = np.zeros(n)
        self._qd = np.zeros(n)
        self._stamp_s = -math.inf
        self._cmd = np.zeros(n)
        self._cmd_time_s = -math.inf
        self._active = False
        self._wrench_base = np.zeros(6)
        self._cache: tuple[F64, Pose, F64] | None = None

    # -- state -------------------------------------------------------------------------------------------
    def _set_state(self, stamp_s: float, q: F64, qd: F64) -> None:
        """Called by the robot's joint-state callback (holding the robot's state lock)."""
        self._q, self._qd, self._stamp_s = q, qd, stamp_s

    def joint_state(self) -> JointState:
        self._robot._check()
        with self._robot._state_lock:
            return JointState(self._stamp_s, self._q.copy(), self._qd.copy())

    def q(self) -> F64:
        return self.joint_state().q_rad

    def qd(self) -> F64:
        return self.joint_state().qd_rad_s

    def _pose_jac(self) -> tuple[Pose, F64]:
        q = self.q()
        c = self._cache
        if c is None or not np.array_equal(c[0], q):
            pose_b, J_b = self._robot._kinematics_at(self.name, q)
            base = self._robot._base
            pose = Pose(base.p + base.R @ pose_b.p, base.R @ pose_b.R)
            J = np.vstack([base.R @ J_b[:3], base.R @ J_b[3:]])
            J.flags.writeable = False
            c = self._cache = (q, pose, J)
        return c[1], c[2]

    def tip_pose(self) -> Pose:
        pose = self._pose_jac()[0]
        return Pose(pose.p.copy(), pose.R.copy())

    def jacobian(self) -> F64:
        return self._pose_jac()[1]

    def estimated_wrench(self) -> F64:
        """The wrench on the end effector (6,) [N, N m], world frame (from the robot's base frame)."""
        self._robot._check()
        R = self._robot._base.R
        with self._robot._state_lock:
            w = self._wrench_base.copy()
        return np.concatenate([R @ w[:3], R @ w[3:]])

    # -- commands ----------------------------------------------------------------------------------------
    def command_joint_velocities(self, qd_rad_s: ArrayLike) -> F64:
        qd = np.asarray(qd_rad_s, dtype=float)
        if qd.shape != self._cmd.shape:
            raise InputError(f"qd_rad_s: expected shape {self._cmd.shape}, got {qd.shape}")
        r = self._robot
        state = self.joint_state()  # raises on a failed link
        try:
            safe = r.safety.filter(self.name, r.now(), state.q_rad, qd, self.tip_pose().p,
                                   self.estimated_wrench()[:3])
        except Exception:
            self.halt()
            raise
        with r._cmd_lock:
            self._cmd = safe
            self._cmd_time_s = r.now()
            self._active = True
            r._send_velocity(self, safe)
        return safe

    def halt(self) -> None:
        """Zero the command and hold the current position (one hold command; the re-sending stops)."""
        r = self._robot
        with r._cmd_lock:
            self._active = False
            self._cmd = np.zeros(len(self._cmd))
            if r._failure is None and not r._closed:
                r._send_hold(self)

    def open_gripper(self) -> None:
        self._robot._check()
        self._robot._gripper(self, close=False)

    def close_gripper(self) -> None:
        self._robot._check()
        self._robot._gripper(self, close=True)

    def grasp_status(self) -> GraspStatus:
        self._robot._check()
        return self._robot._grasp_status(self)


class RosRobot(RobotBase["RosArm"]):
    """Base of the ROS adapters (use :func:`dressbot.ros.connect`, or a subclass directly on an
    initialised node).

    Args:
        robot: ``"baxter"`` or ``"wam"``.
        base_pos: the robot base's position in the world (3,) [m]; ``base_yaw_rad``: its yaw.
        control_period_s: period of :meth:`step` [s].
        safety: dressbot's safety limits (enforced here before anything is published).
        stale_periods: joint states older than this many periods are stale.
    """

    #: nominal joint-state period of the robot [s] (subclasses)
    state_period_s = 0.01

    def __init__(self, robot: str, base_pos: ArrayLike = (0.0, 0.0, 0.0), base_yaw_rad: float = 0.0,
                 control_period_s: float = CONTROL_PERIOD_S, safety: SafetyConfig | None = None,
                 stale_periods: int = STALE_PERIODS) -> None:
        import rospy

        self._rospy = rospy
        self._identify(robot, control_period_s)
        self.stale_after_s = stale_periods * self.control_period_s
        self._base = Pose(check_array(base_pos, "base_pos", shape=(3,)).copy(), rot_z(float(base_yaw_rad)))
        arms = self.description.arms
        self.safety = SafetyMonitor.for_arms(safety or SafetyConfig(), arms)
        self.arms: dict[str, RosArm] = {n: self._make_arm(a) for n, a in arms.items()}
        self._state_lock = threading.Lock()
        self._state_cond = threading.Condition(self._state_lock)
        self._cmd_lock = threading.RLock()
        self._kin_lock = threading.Lock()
        self._failure: RobotConnectionError | None = None
        self._closed = False
        self._sim_time = use_sim_time()
        self._tick_target: float | None = None
        self._last_step_s = -math.inf
        self.overruns = 0
        self._clock_seen = (self.now(), time.monotonic())
        self._pubs: list[Any] = []
        self._subs: list[Any] = []
        self._robot_nodes: set[str] = set()
        self._undelivered_since: float | None = None
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()

    def _make_arm(self, desc: ArmDescription) -> RosArm:
        return RosArm(self, desc)

    # -- set-up helpers ----------------------------------------------------------------------------------
    def _publisher(self, topic: str, msg_type: Any, latch: bool = False) -> Any:
        pub = self._rospy.Publisher(topic, msg_type, queue_size=10, latch=latch, tcp_nodelay=True)
        self._pubs.append(pub)
        return pub

    def _subscriber(self, topic: str, msg_type: Any, callback: Callable[[Any], None]) -> Any:
        sub = self._rospy.Subscriber(topic, msg_type, callback, queue_size=10, tcp_nodelay=True)
        self._subs.append(sub)
        return sub

    def _start_threads(self, master_uri: str | None) -> None:
        self._threads = [threading.Thread(target=self._sender, name=f"dressbot-{self.name}-sender", daemon=True),
                         threading.Thread(target=self._watchdog, args=(master_uri,),
                                          name=f"dressbot-{self.name}-watchdog", daemon=True)]
        for t in self._threads:
            t.start()

    def wait_for_subscribers(self, publishers: list[Any], timeout_s: float = REPLY_TIMEOUT_S) -> None:
        """Block until the robot subscribes to each of ``publishers`` (commands sent before are lost).

        Raises:
            RobotConnectionError: a topic has no subscriber after ``timeout_s`` (wall clock).
        """
        deadline = time.monotonic() + timeout_s
        for pub in publishers:
            while pub.get_num_connections() == 0:
                if time.monotonic() > deadline:
                    raise RobotConnectionError(f"nothing subscribes to {pub.resolved_name} (the {self.name}'s "
                                               f"command topic) after {timeout_s:.0f} s")
                time.sleep(0.005)

    def wait_for_state(self, timeout_s: float = REPLY_TIMEOUT_S) -> None:
        """Block until every arm has a joint state (the robot is talking to us).

        Raises:
            RobotConnectionError: nothing arrived within ``timeout_s`` (wall clock), or the robot's stamps
                are far from this node's ROS time (clocks not synchronised, or ``/use_sim_time`` differs).
        """
        deadline = time.monotonic() + timeout_s
        with self._state_cond:
            while any(a._stamp_s == -math.inf for a in self.arms.values()):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RobotConnectionError(
                        f"no joint states from the {self.name} on {self.state_topic} within {timeout_s:.0f} s",
                        hint=f"is the robot (or `dressbot ros serve --robot {self.name}`) running on this master?")
                self._state_cond.wait(min(left, 0.05))
        while True:  # with simulated time, the first /clock may still be on its way
            skew = self.now() - min(a._stamp_s for a in self.arms.values())
            if abs(skew) <= 1.0 or time.monotonic() > deadline:
                break
            time.sleep(0.005)
        if abs(skew) > 1.0:
            raise RobotConnectionError(
                f"the {self.name}'s joint-state stamps are {skew:.1f} s from this node's ROS time",
                hint="start `dressbot ros serve` before the client (it sets /use_sim_time), or synchronise the "
                     "clocks (chrony) with the robot")
        self._clock_seen = (self.now(), time.monotonic())
        self._robot_nodes = self._publisher_nodes(self.state_topic)

    def _publisher_nodes(self, topic: str) -> set[str]:
        """Names of the nodes publishing ``topic`` (the robot's driver), from the master."""
        import rosgraph

        try:
            pubs, _, _ = rosgraph.Master(self._rospy.get_name()).getSystemState()
        except Exception:  # no master answer: fall back to counting connections
            return set()
        name = self._rospy.resolve_name(topic)
        return {n for t, nodes in pubs if t == name for n in nodes}

    def _delivered(self, pub: Any) -> bool:
        """Whether the robot's node is connected to ``pub`` (any subscriber if its name is unknown)."""
        if not self._robot_nodes:
            return bool(pub.get_num_connections() > 0)
        return any(info[1] in self._robot_nodes for info in pub.impl.get_stats_info())

    # -- protocol: robot ---------------------------------------------------------------------------------
    state_topic = ""


    def base_pose(self) -> Pose:
        return Pose(self._base.p.copy(), self._base.R.copy())

    def now(self) -> float:
        return float(self._rospy.get_time())

    def step(self) -> None:
        """Sleep to the next control tick (ROS time), then wait for the joint states of that instant."""
        self._check()
        now = self.now()
        period = self.control_period_s
        if self._tick_target is None:
            # align the ticks with the joint-state stamps, so that the state read after a step is of it
            stamp = min(a._stamp_s for a in self.arms.values())
            k = max(1, math.ceil((now - stamp) / period + 1e-9))
            target = stamp + k * period
        else:
            target = self._tick_target + period
            if now - target >= period:  # more than a period late: skip the ticks missed
                self.overruns += 1
                target += math.ceil((now - target) / period) * period
        self._tick_target = target
        # a step is never empty: it waits for the clock to pass the previous step's end as well
        self._sleep_until(max(target, self._last_step_s + 1e-6))
        self._wait_for_state_at(target)
        self._last_step_s = self.now()

    def _sleep_until(self, target_s: float) -> None:
        if not self._sim_time:
            left = target_s - self.now()
            if left > 0:
                time.sleep(left)
            self._check()
            return
        cond = self._rospy.rostime.get_rostime_cond()
        wall_deadline = time.monotonic() + CLOCK_TIMEOUT_S
        while self.now() < target_s - 1e-9:
            self._check()  # (not holding the clock's condition: /clock updates go on meanwhile)
            if time.monotonic() > wall_deadline:
                self._fail(RobotConnectionError(
                    f"ROS time stopped: no /clock for {CLOCK_TIMEOUT_S:.0f} s (the simulator is gone)"))
                self._check()
            with cond:
                if self.now() < target_s - 1e-9:
                    cond.wait(0.01)

    def _wait_for_state_at(self, target_s: float) -> None:
        fresh_after = target_s - self.state_period_s + 1e-6
        wall_deadline = time.monotonic() + CLOCK_TIMEOUT_S
        with self._state_cond:
            while min(a._stamp_s for a in self.arms.values()) < fresh_after:
                if self._failure is not None or time.monotonic() > wall_deadline:
                    break
                if self._state_age() > self.stale_after_s + self.control_period_s:
                    break
                self._state_cond.wait(0.002)
        self._check()



    @property
    def sim(self) -> None:
        """None: this is a real robot (or one served over ROS)."""
        return None

    def close(self) -> None:
        """Hold every arm, stop the threads and unregister every topic."""
        if self._closed:
            return
        for arm in self.arms.values():
            if arm._active and self._failure is None:
                arm.halt()
        self._closed = True
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2)
        self._on_close()
        for x in self._subs + self._pubs:
            x.unregister()
        self._subs.clear()
        self._pubs.clear()

    def _on_close(self) -> None:
        """Subclass hook, before the topics are unregistered."""

    # -- health ------------------------------------------------------------------------------------------
    @property
    def failure(self) -> RobotConnectionError | None:
        """The latched failure, if any."""
        return self._failure

    def _check(self) -> None:
        """Raise the latched failure; detect stale joint states."""
        if self._failure is not None:
            raise self._failure
        if self._closed:
            raise RobotConnectionError(f"the {self.name} connection is closed")
        age = self._stale_age()
        if age is not None:
            self._fail(self._stale_error(age))
            raise self._failure  # type: ignore[misc]

    def _state_age(self) -> float:
        return self.now() - min(a._stamp_s for a in self.arms.values())

    def _stale_age(self) -> float | None:
        """The joint states' age if they are stale, else None. A state that looks stale is given one more
        control period (wall clock) to arrive: this process's own receive thread may be the late one."""
        if self._state_age() <= self.stale_after_s:
            return None
        deadline = time.monotonic() + self.control_period_s
        with self._state_cond:
            while (age := self._state_age()) > self.stale_after_s:
                left = deadline - time.monotonic()
                if left <= 0:
                    return age
                self._state_cond.wait(min(left, 0.002))
        return None

    def _stale_error(self, age: float) -> RobotConnectionError:
        return RobotConnectionError(
            f"stale joint states: the newest on {self.state_topic} is {age:.3f} s old "
            f"(more than {STALE_PERIODS} control periods, {self.stale_after_s:.3f} s)")

    def _fail(self, error: RobotConnectionError) -> None:
        """Latch ``error``: command a hold once, then nothing."""
        with self._cmd_lock:
            if self._failure is not None:
                return
            log.error("%s: %s", self.name, error)
            for arm in self.arms.values():
                arm._active = False
                try:
                    self._send_hold(arm)
                except Exception as exc:  # the link is failing: best effort
                    log.warning("%s: hold command for %s not sent (%s)", self.name, arm.name, exc)
            self._failure = error

    def _sender(self) -> None:
        """Re-send active commands at RESEND_HZ; expire them after the command timeout."""
        period = 1.0 / RESEND_HZ
        next_wall = time.monotonic()
        while not self._stop.is_set():
            next_wall += period
            time.sleep(max(0.0, next_wall - time.monotonic()))
            if time.monotonic() - next_wall > 10 * period:
                next_wall = time.monotonic()
            if self._failure is not None:
                continue
            now = self.now()
            with self._cmd_lock:
                for arm in self.arms.values():
                    if not arm._active:
                        continue
                    if now - arm._cmd_time_s >= self.command_timeout_s - 1e-9:
                        arm.halt()  # the protocol's command timeout: hold, not an error
                    else:
                        self._send_velocity(arm, arm._cmd)
            try:
                self._health(now)
            except RobotConnectionError as exc:
                self._fail(exc)

    def _watchdog(self, master_uri: str | None) -> None:
        from dressbot.ros.master import master_alive

        while not self._stop.wait(MASTER_CHECK_PERIOD_S):
            if self._failure is not None:
                continue
            if master_uri is not None and not master_alive(master_uri, timeout_s=MASTER_CHECK_PERIOD_S):
                self._fail(RobotConnectionError(f"the ROS master at {master_uri} does not answer any more",
                                                hint="restart roscore and the robot's nodes, then reconnect"))
                continue
            now, wall = self.now(), time.monotonic()
            if self._sim_time:
                if now > self._clock_seen[0]:
                    self._clock_seen = (now, wall)
                elif wall - self._clock_seen[1] > CLOCK_TIMEOUT_S:
                    self._fail(RobotConnectionError(
                        f"ROS time stopped: no /clock for {CLOCK_TIMEOUT_S:.0f} s (the simulator is gone)"))

    def _health(self, now: float) -> None:
        """Checks run by the sender thread while a command is active."""
        active = [a for a in self.arms.values() if a._active]
        if not active:
            self._undelivered_since = None
            return
        age = self._stale_age()
        if age is not None:
            raise self._stale_error(age)
        if all(self._delivered(p) for a in active for p in self._command_publishers(a)):
            self._undelivered_since = None
        elif self._undelivered_since is None:
            self._undelivered_since = now
        elif now - self._undelivered_since >= self.command_timeout_s:
            raise RobotConnectionError(
                f"the {self.name}'s joint commands reach no robot (no subscription by "
                f"{', '.join(sorted(self._robot_nodes)) or 'any node'} for {self.command_timeout_s:.1f} s): "
                "its command timeout has made it hold")

    def _command_publishers(self, arm: RosArm) -> list[Any]:
        """The publishers that carry ``arm``'s commands (subclasses)."""
        return []

    # -- kinematics --------------------------------------------------------------------------------------
    def _kinematics_at(self, arm: str, q: F64) -> tuple[Pose, F64]:
        with self._kin_lock:
            return self.kinematics.tip_pose_and_jacobian(arm, q)

    # -- robot-specific (subclasses) ---------------------------------------------------------------------
    def _send_velocity(self, arm: RosArm, qd: F64) -> None:
        raise NotImplementedError

    def _send_hold(self, arm: RosArm) -> None:
        raise NotImplementedError

    def _gripper(self, arm: RosArm, close: bool) -> None:
        raise NotImplementedError

    def _grasp_status(self, arm: RosArm) -> GraspStatus:
        raise NotImplementedError

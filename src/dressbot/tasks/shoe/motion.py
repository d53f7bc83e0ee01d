"""Robot motion of the shoe assistant (seed 002, §II-C7): delivery pose eqs. (4)-(7), approach
through directional points above a marker, and :class:`ShoeMotion`, the one motion layer of the
assistant over the robot protocol (the MuJoCo WAM, the kinematic WAM, or a real WAM adapter).

All positions are in the robot (WAM base) frame [m].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.ik import IKConfig, IKResult, solve_ik, solve_ik_for_robot
from dressbot.core.checks import check_vector
from dressbot.core.errors import InputError, UnreachableError
from dressbot.hri.pointing import planar_angle
from dressbot.robots.model import RobotKinematics
from dressbot.tasks.shoe.config import MotionConfig
from dressbot.tasks.shoe.personalization import DeliveryOffset

if TYPE_CHECKING:
    from dressbot.sim.interfaces import GraspStatus, Robot

F64 = NDArray[np.float64]


def knee_ankle_angle(p_ankle: ArrayLike, p_knee: ArrayLike) -> float:
    """Eqs. (4)-(6): angle beta of the ankle relative to the knee from the robot's x axis [rad]."""
    a = check_vector(p_ankle, "p_ankle", 3)
    k = check_vector(p_knee, "p_knee", 3)
    p_a_k = a - k  # seed 002, eq. (4)
    return planar_angle(float(p_a_k[0]), float(p_a_k[1]))  # eqs. (5)-(6)


def delivery_position(p_ankle: ArrayLike, p_knee: ArrayLike, offset: DeliveryOffset) -> F64:
    """Eq. (7): gripper position d_xy beyond the ankle along the knee->ankle axis and d_z above it.

    Args:
        p_ankle: (3,) right ankle [m].
        p_knee: (3,) right knee [m].
        offset: delivery offsets (d_xy, d_z).

    Returns:
        p_r: (3,) end-effector position [m].
    """
    a = check_vector(p_ankle, "p_ankle", 3)
    beta = knee_ankle_angle(a, p_knee)
    return np.array([
        a[0] + offset.d_xy_m * math.cos(beta),  # seed 002, eq. (7)
        a[1] + offset.d_xy_m * math.sin(beta),
        a[2] + offset.d_z_m,
    ])


def approach_waypoints(p_marker: ArrayLike, approach_height_m: float) -> list[F64]:
    """Directional points to grasp the ribbon from above: above the marker, then down to it (§II-C7)."""
    m = check_vector(p_marker, "p_marker", 3)
    return [m + np.array([0.0, 0.0, approach_height_m]), m.copy()]


#: joint speed of the synchronised moves: peak speed of the joint that moves furthest [rad/s] (chosen,
#: well below the WAM's limits)
JOINT_SPEED_RAD_S = 0.8
#: peak of the minimum-jerk velocity profile relative to the mean speed
MIN_JERK_PEAK = 1.875
#: a directional point is solved when the IK's position error is at most this [m] (chosen); the
#: fingers-down orientation is a preference, not a requirement
IK_ACCEPT_M = 1e-3
#: IK solutions stay this far inside the joint limits [rad]: twice the safety monitor's default margin,
#: inside which a joint move cannot go (chosen)
IK_LIMIT_MARGIN_RAD = 0.02
#: the fast IK: damped least squares on the WAM's kinematic model, fingers down with a weight of 0.1 m/rad
IK_DLS = IKConfig(solver="dls", position_tolerance_m=5e-4, rotation_tolerance_rad=1e-2, max_iterations=60,
                  orientation_cost=0.1, restarts=0, limit_margin_rad=IK_LIMIT_MARGIN_RAD)
#: the fallback IK: mink's QP with restarts (default tolerances)
IK_QP = IKConfig(limit_margin_rad=IK_LIMIT_MARGIN_RAD)
#: fingers pointing down (tool z along -z of the robot frame)
R_DOWN = np.diag([1.0, -1.0, -1.0])
#: cached IK solutions kept at most (the cache is cleared when full)
IK_CACHE_SIZE = 4096


class ShoeMotion:
    """The assistant's motion over the robot protocol: directional points, grasp, release, halt.

    Each directional point (§II-C7) is turned into joint positions by IK on the robot's kinematic model
    (:func:`~dressbot.control.ik.solve_ik_for_robot`: damped least squares, fingers down if possible,
    else position only, else mink's QP with restarts) and reached by the robot's blocking
    :meth:`~dressbot.sim.interfaces.Robot.move_joints` (one synchronised minimum-jerk profile whose peak
    joint speed is :data:`JOINT_SPEED_RAD_S`), which ``should_stop`` (the session's stop/abort request)
    ends early. Grasping closes the gripper and waits ``grasp_time_s``; what the gripper then holds is
    its :meth:`~dressbot.sim.interfaces.Arm.grasp_status`. Durations are the robot's clock.

    Args:
        robot: any robot-protocol WAM (``arm`` names its arm).
        config: home pose, approach height, grasp time.
        should_stop: polled once per control period during moves and gripper waits (True: halt, skip the
            rest of the points).
        carried_oracle: simulator only, for scoring a study: returns the name of the body the gripper
            really carries (``None``: none). Read at every release; never used for decisions.
        arm: the arm's name.

    Raises:
        UnreachableError: the home pose cannot be reached.
    """

    def __init__(self, robot: Robot, config: MotionConfig | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 carried_oracle: Callable[[], str | None] | None = None, arm: str = "arm") -> None:
        self.robot = robot
        self.arm = robot.arm(arm)
        self.arm_name = arm
        self.config = config or MotionConfig()
        self.should_stop = should_stop
        self.carried_oracle = carried_oracle
        self._ik_cache: dict[bytes, tuple[F64, bool]] = {}  # (solution, whether it fell back)
        base = robot.base_pose()
        seed = {arm: np.asarray(self.config.home_seed_rad, dtype=float)}
        res = solve_ik(robot.name, arm, self.config.home_m, R_DOWN, q_init=seed, config=IK_QP)
        if res.position_error_m > IK_ACCEPT_M:
            res = solve_ik(robot.name, arm, self.config.home_m, None, q_init=seed, config=IK_QP)
        if res.position_error_m > IK_ACCEPT_M:
            raise UnreachableError(f"WAM home {self.config.home_m} (robot frame) is not reachable",
                                   hint="move MotionConfig.home_m inside the arm's workspace")
        self.q_home = np.asarray(res.q_rad, dtype=float).copy()
        #: fingers-down orientation the approach keeps (the home pose's, world frame)
        self.R_hold = base.R @ RobotKinematics(robot.name).tip_pose(arm, self.q_home).R
        self.clear_log()

    # ------------------------------------------------------------------ frames and state
    def clear_log(self) -> None:
        """Forget the per-trial records (motion time, tracking errors, grasp outcomes, IK counts)."""
        self.motion_time_s = 0.0
        self.tracking_errors_m: list[float] = []
        self.grasps: list[GraspStatus] = []
        #: grasp status just before each release, and (simulation only) what was really carried then
        self.releases: list[GraspStatus] = []
        self.released_bodies: list[str | None] = []
        self.ik_calls = 0
        self.ik_fallbacks = 0

    def to_world(self, p_robot: ArrayLike) -> F64:
        """Robot-frame point (3,) [m] to the world frame (through the robot's base pose)."""
        base = self.robot.base_pose()
        return base.p + base.R @ np.asarray(p_robot, dtype=float)

    def tip_position(self) -> F64:
        """Gripper tip in the robot frame (3,) [m]."""
        base = self.robot.base_pose()
        return base.R.T @ (self.arm.tip_pose().p - base.p)

    # ------------------------------------------------------------------ IK
    def _solve_world(self, p_world: F64, R_world: F64 | None, configs: tuple[IKConfig, ...]) -> IKResult:
        best: IKResult | None = None
        for cfg in configs:
            for R in ((R_world, None) if R_world is not None else (None,)):
                res = solve_ik_for_robot(self.robot, self.arm_name, p_world, R, config=cfg)
                if best is None or res.position_error_m < best.position_error_m:
                    best = res
                if res.position_error_m <= IK_ACCEPT_M:
                    return res
        assert best is not None
        return best

    def solve(self, p_robot: ArrayLike) -> F64:
        """Joint vector (n,) [rad] placing the tip at ``p_robot`` (robot frame), fingers down if possible.

        Damped least squares from the current joints (fingers down, then position only); if neither
        reaches :data:`IK_ACCEPT_M`, mink's QP with restarts (an *IK fallback*). Solutions are cached by
        the exact target and start joints, so a cached answer is the one a fresh solve would give; the
        counts (``ik_calls``, ``ik_fallbacks``) are those of the solves, cached or not, so a trial's record
        does not depend on what its worker process solved before.
        """
        target = self.to_world(p_robot)
        q0 = self.arm.q()
        key = target.tobytes() + q0.tobytes()
        self.ik_calls += 1
        hit = self._ik_cache.get(key)
        if hit is not None:
            q_hit, fell_back = hit
            self.ik_fallbacks += fell_back
            return q_hit.copy()
        res = self._solve_world(target, self.R_hold, (IK_DLS,))
        fell_back = res.position_error_m > IK_ACCEPT_M
        if fell_back:
            self.ik_fallbacks += 1
            res = self._solve_world(target, self.R_hold, (IK_QP,))
        q = np.asarray(res.q_rad, dtype=float)
        if len(self._ik_cache) >= IK_CACHE_SIZE:
            self._ik_cache.clear()
        self._ik_cache[key] = (q.copy(), fell_back)
        return q

    # ------------------------------------------------------------------ motion
    def _stop_requested(self) -> bool:
        return self.should_stop is not None and self.should_stop()

    def move_through(self, points: list[F64], speed_rad_s: float = JOINT_SPEED_RAD_S) -> float:
        """Seed 002 §II-C7: each directional point -> IK -> joint-space move; returns the time taken [s].

        ``speed_rad_s``: peak speed of the joint that moves furthest [rad/s]. A stop/abort request
        (``should_stop``) halts the arm and skips the remaining points.
        """
        if not speed_rad_s > 0:
            raise InputError(f"move_through: speed_rad_s must be > 0, got {speed_rad_s}")
        t = 0.0
        for p in points:
            if self._stop_requested():
                break
            q_goal = self.solve(p)
            delta = float(np.max(np.abs(q_goal - self.arm.q())))
            res = self.robot.move_joints({self.arm_name: q_goal}, MIN_JERK_PEAK * delta / speed_rad_s,
                                         should_stop=self.should_stop)
            t += res.duration_s
            self.tracking_errors_m.append(float(np.linalg.norm(self.tip_position() - np.asarray(p, dtype=float))))
            if res.interrupted:
                break
        self.motion_time_s += t
        return t

    def put_back(self, p_grasp: ArrayLike) -> float:
        """Put the held shoe back where it was picked up (its grasp point ``p_grasp``, robot frame [m]);
        returns the time taken [s].

        Above it at the approach height, then down at ``place_speed_rad_s`` to ``release_clearance_m``
        above it, open (the shoe drops onto the platform), and back up. The place speed keeps the MuJoCo
        WAM's joint moves from ending below their goal (up to 18 mm at the approach speed), and the
        clearance keeps what remains from pressing a rigidly held shoe into the platform (docs/shoe.md,
        sixth session). A stop/abort request skips the rest (the shoe stays in the gripper).
        """
        m = self.config
        p = check_vector(p_grasp, "p_grasp", 3)
        above = approach_waypoints(p, m.approach_height_m)[0]
        t = self.move_through([above])
        t += self.move_through([p + np.array([0.0, 0.0, m.release_clearance_m])], m.place_speed_rad_s)
        if not self._stop_requested():
            t += self.open_gripper()
            t += self.move_through([above])
        return t

    def _wait(self, duration_s: float) -> float:
        """Hold the arm for ``duration_s`` of the robot's clock (the gripper closing or opening).

        ``should_stop`` is still polled every control period (a stop heard now is noted at once; the arm
        already holds, and the gripper finishes its stroke, so what it holds is what it reports)."""
        t0 = self.robot.now()
        self.halt()
        n = max(1, int(math.ceil(duration_s / self.robot.control_period_s - 1e-9)))
        for _ in range(n):
            self._stop_requested()
            self.robot.step()
        t = self.robot.now() - t0
        self.motion_time_s += t
        return t

    def close_gripper(self) -> float:
        """Grasp; returns the time taken [s]. The outcome is appended to :attr:`grasps`."""
        self.arm.close_gripper()
        t = self._wait(self.config.grasp_time_s)
        self.grasps.append(self.arm.grasp_status())
        return t

    def open_gripper(self) -> float:
        """Release; returns the time taken [s]. What was held is appended to :attr:`releases`."""
        self.releases.append(self.arm.grasp_status())
        self.released_bodies.append(self.carried_oracle() if self.carried_oracle is not None else None)
        self.arm.open_gripper()
        return self._wait(self.config.grasp_time_s)

    def grasp_status(self) -> GraspStatus:
        """What the gripper holds now (the protocol's grasp status)."""
        return self.arm.grasp_status()

    def halt(self) -> None:
        """Stop every arm now and hold position (the protocol's halt)."""
        for arm in self.robot.arms.values():
            arm.halt()

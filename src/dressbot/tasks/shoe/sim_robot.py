"""The simulated WAM in the MuJoCo shoe scene as a :class:`~dressbot.tasks.shoe.motion.ShoeRobot`.

Each directional point (§II-C7) is turned into joint positions by IK and reached by a synchronised
joint-space move through the safety monitor (every joint follows the same smooth quintic time profile;
the duration is set by the joint that needs longest at ``joint_speed_rad_s``), then a short settle of the
position servos. Grasping welds the shoe whose grasp site is nearest the fingers (``SimArm.grasp``).
Positions are given in the robot frame (WAM base) like every other part of the assistant.

IK: a damped least-squares iteration on a scratch copy of the world's kinematics (tip position, and the
fingers pointing down with a lower weight), started at the current joints; if it does not converge the
QP solver of ``dressbot.control.ik`` (mink, with restarts) is used. Solutions for the same target from the
same start are cached (the study resets one world per worker between trials, so the approach points of
the shoes and the home pose are solved once).
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressbot.control.ik import solve_ik_for_arm
from dressbot.core.errors import UnreachableError
from dressbot.core.transforms import rotation_error
from dressbot.tasks.shoe.config import MotionConfig
from dressbot.tasks.shoe.scene import ShoeScene

F64 = NDArray[np.float64]

#: joint speed of the synchronised moves [rad/s] (chosen, well below the WAM's limits)
JOINT_SPEED_RAD_S = 0.8
#: settle after a move until the tip is this close to the IK target [m] (chosen)
SETTLE_TOLERANCE_M = 2e-3
#: longest settle after a move [s] (chosen)
SETTLE_TIMEOUT_S = 0.5
#: weight of the orientation error in the damped least-squares IK (tip position weight 1) [m/rad]
ORIENTATION_WEIGHT_M = 0.1


class SimWamRobot:
    """Drives ``scene.world.arm("arm")``.

    Args:
        scene: the built shoe scene.
        config: speeds, home pose, grasp time.
        control_period_s: control period [s] (a multiple of the world's timestep).
        interrupt: returns True to stop a motion early (e.g. ``session.interrupt_requested``).
        on_step: called after every control step (e.g. a live viewer update).
    """

    def __init__(self, scene: ShoeScene, config: MotionConfig | None = None, control_period_s: float = 0.01,
                 interrupt: Callable[[], bool] | None = None, on_step: Callable[[], None] | None = None) -> None:
        self.scene = scene
        self.world = scene.world
        self.arm = self.world.arm("arm")
        self.config = config or MotionConfig()
        self.dt = control_period_s
        self.interrupt = interrupt
        self.on_step = on_step
        self._z0 = scene.scene.robot_base_z_m
        self._scratch = mujoco.MjData(self.world.model)
        self._ik_cache: dict[tuple[int, ...], F64] = {}
        self.ik_calls = 0
        self.ik_fallbacks = 0
        self.R_down = np.diag([1.0, -1.0, -1.0])  # tool z pointing down
        home_w = self._to_world(np.array(self.config.home_m))
        res = solve_ik_for_arm(self.arm, home_w, self.R_down)
        if not res.converged:
            res = solve_ik_for_arm(self.arm, home_w, None)
        if not res.converged:
            raise UnreachableError(f"WAM home {self.config.home_m} is not reachable")
        self.q_home = np.asarray(res.q_rad, dtype=float).copy()
        self.arm.set_q(self.q_home)
        self.arm.open_gripper()
        self.R_hold = self.arm.tip_pose().R.copy()
        self.held: str | None = None
        self.released: list[str | None] = []
        self.tracking_errors_m: list[float] = []
        self.motion_time_s = 0.0

    def reset(self) -> None:
        """Back to the scene's initial state (shoes on the platform, gripper open, arm at home)."""
        self.world.reset()
        self.arm.release()
        self.arm.set_q(self.q_home)
        self.arm.open_gripper()
        mujoco.mj_forward(self.world.model, self.world.data)
        self.held = None
        self.released = []
        self.ik_calls = 0
        self.ik_fallbacks = 0
        self.tracking_errors_m = []
        self.motion_time_s = 0.0

    def _to_world(self, p: F64) -> F64:
        return np.asarray(p, dtype=float) + np.array([0.0, 0.0, self._z0])

    def tip_position(self) -> F64:
        return self.arm.tip_pose().p - np.array([0.0, 0.0, self._z0])

    def _substeps(self) -> int:
        return max(1, int(round(self.dt / self.world.timestep_s)))

    def _wait(self, duration_s: float) -> float:
        """Step the world for ``duration_s`` holding the arm (gripper opening/closing)."""
        n = self._substeps()
        t = 0.0
        while t < duration_s - 1e-9:
            self.world.step(n)
            t += n * self.world.timestep_s
            if self.on_step is not None:
                self.on_step()
        self.motion_time_s += t
        return t

    # ------------------------------------------------------------------ IK
    def _dls_ik(self, p_world: F64, R_world: F64 | None, q0: F64, iterations: int = 60) -> tuple[F64, float]:
        """Damped least squares on the world's own kinematics; returns (q, remaining position error [m])."""
        m, d = self.world.model, self._scratch
        qadr, dadr, site = self.arm._qadr, self.arm._dadr, self.arm._tip
        d.qpos[:] = self.world.data.qpos
        q = q0.copy()
        jacp = np.zeros((3, m.nv))
        jacr = np.zeros((3, m.nv))
        err_p = np.inf
        lam2 = 1e-4
        for _ in range(iterations):
            d.qpos[qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            e_p = p_world - d.site_xpos[site]
            err_p = float(np.linalg.norm(e_p))
            mujoco.mj_jacSite(m, d, jacp, jacr, site)
            if R_world is not None:
                e_r = rotation_error(R_world, d.site_xmat[site].reshape(3, 3))
                if err_p < 5e-4 and float(np.linalg.norm(e_r)) < 1e-2:
                    break
                J = np.vstack([jacp[:, dadr], ORIENTATION_WEIGHT_M * jacr[:, dadr]])
                e = np.concatenate([e_p, ORIENTATION_WEIGHT_M * e_r])
            else:
                if err_p < 5e-4:
                    break
                J, e = jacp[:, dadr], e_p
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(J.shape[0]), e)
            step = float(np.max(np.abs(dq)))
            if step > 0.3:
                dq *= 0.3 / step
            q = np.clip(q + dq, self.arm.lower_rad, self.arm.upper_rad)
        return q, err_p

    def solve(self, p_robot: F64) -> F64:
        """Joint vector (7,) [rad] placing the tip at ``p_robot`` (robot frame), fingers down if possible."""
        target = self._to_world(p_robot)
        q0 = self.arm.q()
        key = (*np.round(target * 1000).astype(int).tolist(), *np.round(q0 * 100).astype(int).tolist())
        hit = self._ik_cache.get(key)
        if hit is not None:
            return hit.copy()
        self.ik_calls += 1
        q, err = self._dls_ik(target, self.R_hold, q0)
        if err > 1e-3:  # fingers-down not reachable there: position only, from the current joints
            q, err = self._dls_ik(target, None, q0)
        if err > 1e-3:
            self.ik_fallbacks += 1
            res = solve_ik_for_arm(self.arm, target, self.R_hold)
            if not res.converged:
                res = solve_ik_for_arm(self.arm, target, None)
            q = np.asarray(res.q_rad, dtype=float)
        if len(self._ik_cache) > 4096:
            self._ik_cache.clear()
        self._ik_cache[key] = q.copy()
        return q

    # ------------------------------------------------------------------ motion
    def move_through(self, points: list[F64]) -> float:
        """Seed 002 §II-C7: each directional point -> IK (gripper down) -> joint-space move to it."""
        t = 0.0
        for p in points:
            target = self._to_world(p)
            t += self._joint_move(self.solve(np.asarray(p, dtype=float)), target)
            self.tracking_errors_m.append(float(np.linalg.norm(self.arm.tip_pose().p - target)))
            if self.interrupt is not None and self.interrupt():
                break
        self.arm.hold()
        return t

    def _joint_move(self, q_goal: F64, p_world_target: F64) -> float:
        """Synchronised quintic joint move to ``q_goal``, then settle; returns the simulated time [s]."""
        n = self._substeps()
        h = n * self.world.timestep_s
        q_start = self.arm.q()
        delta = q_goal - q_start
        # quintic s(u) = 10u^3 - 15u^4 + 6u^5 peaks at 1.875 |delta| / T
        duration = max(h, 1.875 * float(np.max(np.abs(delta))) / JOINT_SPEED_RAD_S)
        k = max(1, int(np.ceil(duration / h)))
        duration = k * h
        t = 0.0
        for i in range(k):
            if self.interrupt is not None and self.interrupt():
                self.arm.hold()
                self.motion_time_s += t
                return t
            u0, u1 = i / k, (i + 1) / k
            s0 = u0**3 * (10 - 15 * u0 + 6 * u0**2)
            s1 = u1**3 * (10 - 15 * u1 + 6 * u1**2)
            self.arm.command_joint_velocities(delta * (s1 - s0) / h)
            self.world.step(n)
            t += h
            if self.on_step is not None:
                self.on_step()
        self.arm.command_joint_velocities(np.zeros_like(delta))
        settle = 0.0
        while settle < SETTLE_TIMEOUT_S:
            if float(np.linalg.norm(self.arm.tip_pose().p - p_world_target)) < SETTLE_TOLERANCE_M:
                break
            self.world.step(n)
            settle += h
        self.arm.hold()
        self.motion_time_s += t + settle
        return t + settle

    def close_gripper(self) -> float:
        tip = self.arm.tip_pose().p
        best, dist = None, np.inf
        for c in self.scene.scene.colors:
            d = float(np.linalg.norm(self.world.site_position(f"shoe_{c}_grasp") - tip))
            if d < dist:
                best, dist = c, d
        self.arm.close_gripper()
        if best is not None and dist < 0.05:
            self.arm.grasp(f"shoe_{best}")
            self.held = best
        return self._wait(self.config.grasp_time_s)

    def open_gripper(self) -> float:
        self.released.append(self.held)
        self.arm.release()
        self.held = None
        return self._wait(self.config.grasp_time_s)

    def halt(self) -> None:
        self.arm.hold()

"""The simulated WAM in the MuJoCo shoe scene as a :class:`~dressbot.tasks.shoe.motion.ShoeRobot`.

Each directional point (§II-C7) is turned into joint positions by IK (``dressbot.control.ik``, mink, gripper
fingers down) and reached by a joint-space move (proportional joint velocities, at most 0.8 rad/s) through
the safety monitor. Grasping welds the shoe whose grasp site is nearest the fingers (``SimArm.grasp``).
Positions are given in the robot frame (WAM base) like every other part of the assistant.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from dressbot.control.ik import solve_ik_for_arm
from dressbot.core.errors import UnreachableError
from dressbot.tasks.shoe.config import MotionConfig
from dressbot.tasks.shoe.scene import ShoeScene

F64 = NDArray[np.float64]


class SimWamRobot:
    """Drives ``scene.world.arm("arm")``.

    Args:
        scene: the built shoe scene.
        config: speeds, home pose, grasp time.
        control_period_s: control period [s].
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
        down = np.diag([1.0, -1.0, -1.0])  # tool z pointing down
        home_w = self._to_world(np.array(self.config.home_m))
        res = solve_ik_for_arm(self.arm, home_w, down)
        if not res.converged:
            res = solve_ik_for_arm(self.arm, home_w, None)
        if not res.converged:
            raise UnreachableError(f"WAM home {self.config.home_m} is not reachable")
        self.arm.set_q(res.q_rad)
        self.arm.open_gripper()
        self.R_hold = self.arm.tip_pose().R.copy()
        self.held: str | None = None
        self.tracking_errors_m: list[float] = []

    def _to_world(self, p: F64) -> F64:
        return np.asarray(p, dtype=float) + np.array([0.0, 0.0, self._z0])

    def tip_position(self) -> F64:
        return self.arm.tip_pose().p - np.array([0.0, 0.0, self._z0])

    def _wait(self, duration_s: float) -> float:
        """Step the world for ``duration_s`` holding the arm (gripper opening/closing)."""
        n = max(1, int(round(self.dt / self.world.timestep_s)))
        t = 0.0
        while t < duration_s:
            self.world.step(n)
            t += self.dt
            if self.on_step is not None:
                self.on_step()
        return t

    def move_through(self, points: list[F64]) -> float:
        """Seed 002 §II-C7: each directional point -> IK (gripper down) -> joint-space move to it."""
        t = 0.0
        for p in points:
            target = self._to_world(p)
            res = solve_ik_for_arm(self.arm, target, self.R_hold)
            if not res.converged:
                res = solve_ik_for_arm(self.arm, target, None)
            t += self._joint_move(res.q_rad)
            self.tracking_errors_m.append(float(np.linalg.norm(self.arm.tip_pose().p - target)))
            if self.interrupt is not None and self.interrupt():
                break
        self.arm.hold()
        return t

    def _joint_move(self, q_goal: F64, tol_rad: float = 2e-3, timeout_s: float = 15.0) -> float:
        n = max(1, int(round(self.dt / self.world.timestep_s)))
        t = 0.0
        vmax = 0.8  # [rad/s] per joint, below the WAM limits
        while t < timeout_s:
            if self.interrupt is not None and self.interrupt():
                break
            err = q_goal - self.arm.q()
            if float(np.max(np.abs(err))) < tol_rad:
                break
            qd = np.clip(4.0 * err, -vmax, vmax)
            self.arm.command_joint_velocities(qd)
            self.world.step(n)
            t += self.dt
            if self.on_step is not None:
                self.on_step()
        self.arm.hold()
        return t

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
        self.arm.release()
        self.held = None
        return self._wait(self.config.grasp_time_s)

    def halt(self) -> None:
        self.arm.hold()

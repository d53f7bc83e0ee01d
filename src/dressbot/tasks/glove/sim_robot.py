"""The glove primitives on the simulated Baxter (``dressbot.sim``): joint velocities, joint-torque forces.

:class:`SimDualArm` has the interface of :class:`~dressbot.tasks.glove.robot.KinematicDualArm`, but
each Cartesian command goes through seed 000 eq. (3), ``qd = J^+ V`` (damped pseudo-inverse, with the
start orientation held by a rotational term), to ``SimArm.command_joint_velocities`` and so through the
shared ``SafetyMonitor`` (its force limit is the 15 N stop of baseline 1); the garment's force on each
gripper goes to ``SimArm.set_external_force`` and the controllers read ``SimArm.estimated_wrench()``
(joint-torque noise, damped inverse near singularities, seed 000's deadband). The world holds Baxter,
the shared mannequin ``Hand`` (visual only), the painted glove proxies and the torso camera; perception
renders from this world.

Arm mapping: the glove's ``"left"`` grasp is on the world's -y side of the hand (the robot's right), so
it is driven by Baxter's ``right`` arm, and the glove's ``"right"`` grasp by Baxter's ``left`` arm.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.control.resolved_rate import damped_pinv
from dressbot.core.transforms import rotation_error
from dressbot.tasks.glove.config import RobotModelConfig

log = logging.getLogger(__name__)
F64 = NDArray[np.float64]
ARMS = ("left", "right")
#: glove grasp name -> Baxter arm (see the module docstring)
BAXTER_ARM = {"left": "right", "right": "left"}
BASE_POS_M = (0.0, 0.0, 0.93)
#: orientation gain of the held gripper orientation in eq. (1)/(3) [1/s]
K_ORIENTATION_PER_S = 2.0
#: damping of the pseudo-inverse J^+ in eq. (3)
PINV_DAMPING = 0.02
CAMERA_NAME = "glove_torso"
#: gripper pointing down (tip z axis along world -z) at the start
R_WORLD_GRIPPER_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


class SimDualArm:
    """Baxter's two arms in a ``dressbot.sim`` world, driven by Cartesian commands through eq. (3).

    Args:
        start: {"left": (3,), "right": (3,)} initial grasp-point positions [m] (reached by IK).
        config: force limit and deadband (``RobotModelConfig``; the velocity-error terms of the
            kinematic model are not used: tracking errors come from the simulated servos).
        seed: world seed (the wrench estimator's noise stream).
        hand_xml: MJCF of the mannequin hand (visual only).
        proxies_xml: MJCF of the painted glove proxies (mocap bodies).
        view: the torso camera (``PinholeView``) to add to the world, or None.
    """

    #: the safety monitor of the shared layer is the force stop (GloveWorld.tick does not check)
    monitors_force = True

    def __init__(self, start: dict[str, F64], config: RobotModelConfig, seed: int, hand_xml: str,
                 proxies_xml: str, view: Any = None) -> None:
        from dressbot.control.ik import solve_ik_for_arm
        from dressbot.control.safety import SafetyConfig
        from dressbot.control.wrench import WrenchEstimatorConfig
        from dressbot.sim import CameraSpec, SceneBuilder
        from dressbot.sim.world import rotation_tuple

        self.config = config
        b = SceneBuilder(timestep_s=0.002, floor=False)
        b.add_robot("baxter", pos=BASE_POS_M)
        b.add_body_xml(hand_xml)
        b.add_body_xml(proxies_xml)
        b.safety = SafetyConfig(force_limit_n=config.safety_force_n)
        b.wrench = WrenchEstimatorConfig(deadband_n=config.deadband_n)
        if view is not None:
            T = view.T_world_camera
            fovy = float(2.0 * np.degrees(np.arctan(0.5 * view.height / view.K[1, 1])))
            b.add_camera(CameraSpec(name=CAMERA_NAME, pos=tuple(float(v) for v in T[:3, 3]),  # type: ignore[arg-type]
                                    R_parent_optical=rotation_tuple(T[:3, :3]), fovy_deg=fovy,
                                    width=view.width, height=view.height))
        self.world = b.build(seed=seed)
        self.arms = {a: self.world.arm(BAXTER_ARM[a]) for a in ARMS}
        self.R_hold: dict[str, F64] = {}
        from dressbot.core.transforms import rot_z

        for a in ARMS:
            arm = self.arms[a]
            # gripper down, the yaw about the vertical whose IK solution stays farthest from the joint
            # limits (a joint at its limit leaves eq. (3) a 6-DOF task on 6 joints, which stalls)
            best: tuple[float, Any] | None = None
            for yaw_deg in (0.0, 90.0, 180.0, -90.0):
                res = solve_ik_for_arm(arm, start[a], rot_z(np.radians(yaw_deg)) @ R_WORLD_GRIPPER_DOWN)
                if not res.converged:
                    continue
                margin = float(np.min(np.minimum(res.q_rad - arm.lower_rad, arm.upper_rad - res.q_rad)))
                if best is None or margin > best[0]:
                    best = (margin, res)
            q = best[1].q_rad if best is not None else solve_ik_for_arm(arm, start[a]).q_rad
            arm.set_q(q)
        import mujoco

        mujoco.mj_forward(self.world.model, self.world.data)
        for a in ARMS:
            self.R_hold[a] = self.arms[a].tip_pose().R.copy()
        self.garment_force_n = {a: np.zeros(3) for a in ARMS}
        self.closed = {a: False for a in ARMS}
        self._commanded: set[str] = set()

    def tip_position(self, arm: str) -> F64:
        return self.arms[arm].tip_pose().p.copy()

    def command_velocity(self, arm: str, v_world_m_s: F64, dt_s: float, max_speed_m_s: float) -> None:
        """Seed 000 eq. (3): ``qd = J^+ V`` with ``V = [v; K_R e_R]`` (orientation held), through the
        safety monitor (raises ``SafetyStop``). The world advances in :meth:`advance`."""
        v = np.asarray(v_world_m_s, dtype=float)
        n = float(np.linalg.norm(v))
        if n > max_speed_m_s:
            v = v * (max_speed_m_s / n)
        sim_arm = self.arms[arm]
        pose = sim_arm.tip_pose()
        twist = np.concatenate([v, K_ORIENTATION_PER_S * rotation_error(self.R_hold[arm], pose.R)])
        qd = damped_pinv(sim_arm.jacobian(), PINV_DAMPING) @ twist
        sim_arm.command_joint_velocities(qd)
        self._commanded.add(arm)

    def advance(self, dt_s: float) -> None:
        """Hold the arms that were not commanded this cycle, then step the physics by ``dt_s`` [s]."""
        for a in ARMS:
            if a not in self._commanded:
                self.arms[a].command_joint_velocities(np.zeros(7))
        self._commanded.clear()
        self.world.step(max(1, int(round(dt_s / self.world.model.opt.timestep))))

    def close_at(self, arm: str, target: F64) -> None:
        """Close the gripper on the fabric where it is (the garment model attaches it there)."""
        self.arms[arm].close_gripper()
        self.closed[arm] = True

    def set_garment_force(self, arm: str, force_on_gripper_n: F64) -> None:
        f = np.asarray(force_on_gripper_n, dtype=float).copy()
        self.garment_force_n[arm] = f
        self.arms[arm].set_external_force(f)

    def true_applied_force(self, arm: str) -> F64:
        """Force the gripper applies to the garment (= minus the garment's force on it) [N]."""
        return -self.garment_force_n[arm]

    def estimated_force(self, arm: str) -> F64:
        """Applied force (3,) [N] from the joint-torque wrench estimate (``applied_force_world``)."""
        from dressbot.control.hybrid import applied_force_world

        return applied_force_world(self.arms[arm].estimated_wrench())

    def close(self) -> None:
        self.world.close()


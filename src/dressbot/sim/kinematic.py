"""The kinematic backend of the robot protocol: the ablation without arm dynamics.

Each arm's joints integrate the commanded joint velocities directly (after the same safety monitor),
optionally with a per-arm velocity-tracking gain error and white joint-velocity noise — the
imperfections a velocity-controlled arm shows without its dynamics. Poses and Jacobians come from the
robot's own kinematic model (:class:`~dressbot.robots.model.RobotKinematics`), placed at the base
pose. Garment models couple exactly as in the MuJoCo world (:meth:`SimulatorAccess.add_garment`), and
the wrench estimate is the same Baxter-style estimator fed with the external joint torques ``J^T F`` plus
the estimator's friction and payload errors (no gravity-model error: there is no gravity here).

If a ``scene`` world is given (for cameras and people), the arms' joint values are written into it
after every step, so rendered images show the kinematic arms.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.safety import SafetyConfig, SafetyMonitor
from dressbot.control.wrench import WrenchEstimator, WrenchEstimatorConfig
from dressbot.core.checks import check_array
from dressbot.core.errors import InputError
from dressbot.core.rng import substream
from dressbot.core.transforms import rot_z
from dressbot.robots.description import ArmDescription
from dressbot.sim.interfaces import (
    GarmentCoupling,
    GraspStatus,
    GripperState,
    JointLimits,
    JointState,
    Pose,
)
from dressbot.sim.robot_base import CONTROL_PERIOD_S, RobotBase
from dressbot.sim.world import _clip, garment_force, soft_range

if TYPE_CHECKING:
    from dressbot.sim.world import World

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class KinematicTracking:
    """Imperfections of the kinematic arms (all zero: ideal integration).

    Attributes:
        velocity_gain_sigma: std of a per-arm, per-trial factor on the commanded velocity [-].
        velocity_noise_rad_s: std of white noise added to each joint velocity per step [rad/s].
    """

    velocity_gain_sigma: float = 0.0
    velocity_noise_rad_s: float = 0.0


class KinematicArm:
    """One arm of a :class:`KinematicRobot` (implements :class:`~dressbot.sim.interfaces.Arm`)."""

    def __init__(self, robot: KinematicRobot, desc: ArmDescription, rng: np.random.Generator) -> None:
        self._robot = robot
        self.description = desc
        self.name = desc.name
        self.joint_names = desc.joint_names
        self.limits = JointLimits(np.array([j.lower_rad for j in desc.joints]),
                                  np.array([j.upper_rad for j in desc.joints]),
                                  np.array([j.velocity_limit_rad_s for j in desc.joints]))
        self._rng = rng
        t = robot.tracking
        self.velocity_gain = float(1.0 + rng.normal(0.0, t.velocity_gain_sigma)) if t.velocity_gain_sigma > 0 else 1.0
        self.estimator = WrenchEstimator(robot.wrench_config, substream(robot.seed, f"wrench/{desc.name}"))
        self._q = np.asarray(desc.home_rad, dtype=float).copy()
        self._qd = np.zeros(len(self._q))
        self._cmd = np.zeros(len(self._q))
        self._cmd_time_s = 0.0
        self._f_ext = np.zeros(3)
        self._closed = False
        self._cache_q = b""
        self._cache: tuple[Pose, F64] | None = None

    def _reset(self, tracking_rng: np.random.Generator | None, wrench_rng: np.random.Generator | None) -> None:
        """Home, no command, gripper open, filters empty; new noise streams where given (drawn as at
        construction: the velocity gain first)."""
        if tracking_rng is not None:
            self._rng = tracking_rng
            t = self._robot.tracking
            self.velocity_gain = (float(1.0 + tracking_rng.normal(0.0, t.velocity_gain_sigma))
                                  if t.velocity_gain_sigma > 0 else 1.0)
        self.estimator.reset(wrench_rng)
        self._q = np.asarray(self.description.home_rad, dtype=float).copy()
        self._qd = np.zeros(len(self._q))
        self._cmd = np.zeros(len(self._q))
        self._cmd_time_s = 0.0
        self._f_ext = np.zeros(3)
        self._closed = False
        self._cache = None

    # -- state
    def joint_state(self) -> JointState:
        return JointState(self._robot.now(), self._q.copy(), self._qd.copy())

    def q(self) -> F64:
        return self._q.copy()

    def qd(self) -> F64:
        return self._qd.copy()

    def _pose_jac(self) -> tuple[Pose, F64]:
        # bytes comparison: as np.array_equal for these values, cheaper (see SimArm.jacobian)
        if self._cache is None or self._cache_q != self._q.tobytes():
            pose_b, J_b = self._robot.kinematics.tip_pose_and_jacobian(self.name, self._q)
            base = self._robot._base  # read only here (base_pose() hands out copies)
            pose = Pose(base.p + base.R @ pose_b.p, base.R @ pose_b.R)
            J = np.empty(J_b.shape)
            J[:3] = base.R @ J_b[:3]
            J[3:] = base.R @ J_b[3:]
            J.flags.writeable = False
            self._cache, self._cache_q = (pose, J), self._q.tobytes()
        return self._cache

    def tip_pose(self) -> Pose:
        pose = self._pose_jac()[0]
        return Pose(pose.p.copy(), pose.R.copy())

    def jacobian(self) -> F64:
        return self._pose_jac()[1]

    # -- commands
    def command_joint_velocities(self, qd_rad_s: ArrayLike) -> F64:
        qd = np.asarray(qd_rad_s, dtype=float)
        if qd.shape != self._cmd.shape:
            raise InputError(f"qd_rad_s: expected shape {self._cmd.shape}, got {qd.shape}")
        try:
            safe = self._robot.safety.filter(self.name, self._robot.now(), self._q, qd, self.tip_pose().p,
                                             self.estimator.wrench[:3])
        except Exception:
            self.halt()
            raise
        self._cmd = safe
        self._cmd_time_s = self._robot.now()
        return safe

    def halt(self) -> None:
        """Zero the command now and hold: without dynamics the arm stops at once (its velocity is 0)."""
        self._cmd = np.zeros(len(self._q))
        self._qd = np.zeros(len(self._q))

    def commanded_velocity(self) -> F64:
        """The joint velocity command in force (n,) [rad/s] (after the safety monitor; 0 after a halt)."""
        return self._cmd.copy()

    def set_q(self, q_rad: ArrayLike) -> None:
        """Teleport (scene set-up): joints to ``q_rad`` at rest."""
        self._q = check_array(q_rad, "q_rad", shape=(len(self._q),)).copy()
        self._qd[:] = 0.0
        self._cmd[:] = 0.0

    def open_gripper(self) -> None:
        self._closed = False

    def close_gripper(self) -> None:
        self._closed = True

    def grasp_status(self) -> GraspStatus:
        if not self._closed:
            return GraspStatus.OPEN
        if any(g.holds(self.name) for g in self._robot._garments):
            return GraspStatus.HOLDING
        return GraspStatus.CLOSED_EMPTY

    def estimated_wrench(self) -> F64:
        return self.estimator.wrench.copy()

    @property
    def external_force(self) -> F64:
        """The true external force (3,) [N] on the grasp point (oracle)."""
        return self._f_ext.copy()

    # -- called by KinematicRobot.step
    def _integrate(self, dt_s: float) -> None:
        r = self._robot
        # any(tolist()): ndarray.any()'s truth without numpy's reduction set-up (as SimArm._apply)
        if any(self._cmd.tolist()) and r.now() - self._cmd_time_s >= r.command_timeout_s - 1e-9:
            self.halt()
        qd = self.velocity_gain * self._cmd
        if r.tracking.velocity_noise_rad_s > 0 and any(self._cmd.tolist()):
            qd = qd + self._rng.normal(0.0, r.tracking.velocity_noise_rad_s, size=qd.shape)
        # inside the safety monitor's soft range, as the MuJoCo arm's servo target (sim.world.SimArm._apply)
        lo, hi = soft_range(self, self.limits.lower_rad, self.limits.upper_rad, r.safety.config.position_margin_rad)
        q = _clip(self._q + dt_s * qd, lo, hi)
        self._qd = (q - self._q) / dt_s
        self._q = q

    def _sense(self, n_samples: int) -> None:
        J = self.jacobian()
        # no dynamics: the garment forces plus the model error the robot's estimate makes without a gravity
        # model term (friction, payload); no contacts (this backend has no collision geometry)
        tau = J[:3].T @ self._f_ext + self.estimator.config.model_error_nm(J, self._qd)
        self.estimator.update(J, tau, n_samples=n_samples)

    def _gripper_state(self) -> GripperState:
        pose = self._pose_jac()[0]
        return GripperState(pose.p.copy(), pose.R.copy(), self.jacobian()[:3] @ self._qd, self._closed)


class KinematicSimulatorAccess:
    """:attr:`KinematicRobot.sim`: set-up teleport, garment couplings, truth (as the MuJoCo backend's)."""

    def __init__(self, robot: KinematicRobot) -> None:
        self._robot = robot
        self.world = robot.scene

    def teleport(self, arm: str, q_rad: ArrayLike) -> None:
        self._robot.arm(arm).set_q(q_rad)
        self._robot._mirror()

    def reset(self, seed: int | None = None) -> None:
        """The clock back to 0, every arm at home with no command, its gripper open and its wrench filters
        empty (as :meth:`World.reset`); with ``seed``, every noise stream (tracking, wrench) restarts as in a
        robot built with that seed, so a trial run after others draws the noise of the same trial in a
        fresh robot."""
        r = self._robot
        r._tick = 0
        if seed is not None:
            r.seed = seed
        for name, arm in r.arms.items():
            arm._reset(substream(seed, f"kinematic/{name}") if seed is not None else None,
                       substream(seed, f"wrench/{name}") if seed is not None else None)
        r._advance_garments(0.0)
        r._mirror()

    def add_garment(self, garment: GarmentCoupling) -> None:
        self._robot._garments.append(garment)
        self._robot._advance_garments(0.0)

    def true_external_force(self, arm: str) -> F64:
        return self._robot.arm(arm).external_force

    def person_contact_force_n(self, arm: str) -> float:
        """0: the kinematic arms pass through people (no contact model)."""
        return 0.0

    def set_joint_positions(self, positions: Mapping[str, float]) -> None:
        if self.world is None:
            raise InputError("this kinematic robot has no scene to pose")
        self.world.set_joint_positions(positions)


class KinematicRobot(RobotBase["KinematicArm"]):
    """Robot protocol without dynamics (the kinematic ablation).

    Args:
        robot: ``"baxter"`` or ``"wam"``.
        base_pos: base position in the world (3,) [m]; ``base_yaw_rad``: rotation about the vertical.
        control_period_s: period of :meth:`step` [s].
        safety, wrench: the safety limits and the wrench sensor model (as for the MuJoCo world).
        tracking: velocity-tracking imperfections (default ideal).
        seed: the noise streams' seed.
        scene: optional world whose copies of this robot's joints mirror the kinematic arms (rendering).
    """

    def __init__(self, robot: str, base_pos: ArrayLike = (0.0, 0.0, 0.0), base_yaw_rad: float = 0.0,
                 control_period_s: float = CONTROL_PERIOD_S, safety: SafetyConfig | None = None,
                 wrench: WrenchEstimatorConfig | None = None, tracking: KinematicTracking | None = None,
                 seed: int = 0, scene: World | None = None) -> None:
        self._identify(robot, control_period_s)
        self.seed = seed
        self.tracking = tracking or KinematicTracking()
        self.wrench_config = (wrench or WrenchEstimatorConfig()).for_robot(self.description)
        self._base = Pose(check_array(base_pos, "base_pos", shape=(3,)).copy(), rot_z(float(base_yaw_rad)))
        arms = self.description.arms
        self.safety = SafetyMonitor.for_arms(safety or SafetyConfig(), arms)
        self._tick = 0
        self._garments: list[GarmentCoupling] = []
        self.scene = scene
        self.arms: dict[str, KinematicArm] = {
            n: KinematicArm(self, a, substream(seed, f"kinematic/{n}")) for n, a in arms.items()}
        self._samples_per_step = max(1, int(round(self.control_period_s * self.wrench_config.rate_hz)))
        self._sim = KinematicSimulatorAccess(self)
        self._mirror()


    def base_pose(self) -> Pose:
        return Pose(self._base.p.copy(), self._base.R.copy())

    def now(self) -> float:
        return self._tick * self.control_period_s

    def step(self) -> None:
        """Integrate one control period, advance the garments, sample the wrench estimate."""
        dt = self.control_period_s
        for arm in self.arms.values():
            arm._integrate(dt)
        self._tick += 1
        for arm in self.arms.values():
            arm._sense(self._samples_per_step)
        self._advance_garments(dt)
        self._mirror()

    def _advance_garments(self, dt_s: float) -> None:
        if not self._garments:
            return
        states = {n: a._gripper_state() for n, a in self.arms.items()}
        total = {n: np.zeros(3) for n in self.arms}
        for g in self._garments:
            for n, f in g.advance(self.now(), dt_s, states).items():
                total[n] = total[n] + garment_force(f, n)
        for n, arm in self.arms.items():
            arm._f_ext = total[n]

    def _mirror(self) -> None:
        if self.scene is None:
            return
        self.scene.set_joint_positions({j: v for a in self.arms.values()
                                        for j, v in zip(a.joint_names, a._q.tolist(), strict=True)})



    @property
    def sim(self) -> KinematicSimulatorAccess:
        return self._sim

    def close(self) -> None:
        if self.scene is not None:
            self.scene.close()

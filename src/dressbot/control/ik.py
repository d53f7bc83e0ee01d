"""Inverse kinematics on the robot's own kinematic model: ``mink`` (differential QP IK) or damped least squares.

Both solvers run on a stand-alone copy of the robot (base frame = world origin), so people and props in
the scene never enter them; targets are given in the robot base frame, or in the world frame of any
robot-protocol implementation through :func:`solve_ik_for_robot` (its base pose and current joints).
Joints of the other arm are frozen. The optional minimum distance between the
two arms (seed 003) is a collision-avoidance limit between their link geoms (mink only).

``IKConfig(solver="dls")`` selects :func:`solve_ik_dls`, a damped least-squares iteration over
:class:`~dressbot.robots.model.RobotKinematics` (joint limits by clipping, no collision limits): about
two orders of magnitude faster than the QP for one arm, for loops that solve many targets.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError, UnreachableError
from dressbot.core.geometry import vector_norm
from dressbot.core.transforms import rotation_error
from dressbot.robots import get_robot
from dressbot.robots.model import RobotKinematics, robot_model

if TYPE_CHECKING:
    from dressbot.sim.interfaces import Robot

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class IKConfig:
    """Parameters of the IK iteration.

    Attributes:
        position_tolerance_m, rotation_tolerance_rad: convergence thresholds.
        max_iterations: iteration budget.
        dt_s: integration step of the differential IK [s].
        orientation_cost: weight of the orientation error (0: position only).
        posture_cost: weight pulling towards the initial configuration (regularisation).
        min_arm_distance_m: minimum distance between the two arms' geoms (None: not enforced).
        restarts: further attempts from random joint vectors (drawn from ``restart_seed``) when the
            first attempt, from the given initial configuration, ends in a local minimum.
        restart_seed: seed of the restart configurations (IK stays deterministic).
        solver: ``"mink"`` (QP with limits, the default) or ``"dls"`` (:func:`solve_ik_dls`).
        dls_damping: damping lambda of the least-squares step (``dls`` only) [m].
        dls_max_step_rad: largest joint change of one iteration (``dls`` only) [rad].
        limit_margin_rad: keep the solution this far inside the joint limits [rad] (e.g. at least the
            safety monitor's ``position_margin_rad``, inside which a joint move cannot go).
    """

    position_tolerance_m: float = 1e-3
    rotation_tolerance_rad: float = 1e-2
    max_iterations: int = 200
    dt_s: float = 0.05
    orientation_cost: float = 1.0
    posture_cost: float = 1e-3
    min_arm_distance_m: float | None = None
    restarts: int = 6
    restart_seed: int = 1
    solver: str = "mink"
    dls_damping: float = 1e-2
    dls_max_step_rad: float = 0.3
    limit_margin_rad: float = 0.0


class IKResult(NamedTuple):
    """IK outcome: arm joint vector (n,) [rad], convergence and the remaining errors."""

    q_rad: F64
    converged: bool
    position_error_m: float
    rotation_error_rad: float
    iterations: int


def _arm_geoms(model: mujoco.MjModel, arm_prefix: str) -> list[int]:
    out = []
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body.startswith(arm_prefix + "_") and model.geom_contype[g] != 0:
            out.append(g)
    return out


def solve_ik(
    robot: str,
    arm: str,
    p_base_des: ArrayLike,
    R_base_des: ArrayLike | None = None,
    q_init: Mapping[str, ArrayLike] | None = None,
    config: IKConfig = IKConfig(),
    raise_on_failure: bool = False,
) -> IKResult:
    """Joint vector of ``arm`` placing its grasp point at ``p_base_des`` (3,) [m] in the robot base frame.

    Args:
        robot: ``"baxter"`` or ``"wam"``.
        arm: arm name.
        p_base_des: target position (3,) [m], robot base frame.
        R_base_des: target orientation (3, 3) in the base frame (None: position only).
        q_init: initial joint vectors per arm name (default: home).
        config: iteration parameters.
        raise_on_failure: raise :class:`UnreachableError` when not converged.
    """
    if config.solver == "dls":
        return solve_ik_dls(robot, arm, p_base_des, R_base_des, q_init=(q_init or {}).get(arm), config=config,
                            raise_on_failure=raise_on_failure)
    if config.solver != "mink":
        raise InputError(f"IKConfig.solver: expected 'mink' or 'dls', got {config.solver!r}")
    import mink

    desc = get_robot(robot)
    arm_desc = desc.arm(arm)
    model = robot_model(robot)
    p_des = check_array(p_base_des, "p_base_des", shape=(3,))
    R_des = None if R_base_des is None else check_array(R_base_des, "R_base_des", shape=(3, 3))
    q0 = np.zeros(model.nq)
    for name, a in desc.arms.items():
        qa = np.asarray((q_init or {}).get(name, a.home_rad), dtype=float)
        for jn, v in zip(a.joint_names, qa, strict=True):
            q0[model.jnt_qposadr[model.joint(jn).id]] = v
    arm_qadr = np.array([model.jnt_qposadr[model.joint(j).id] for j in arm_desc.joint_names])
    lo = np.array([j.lower_rad for j in arm_desc.joints])
    hi = np.array([j.upper_rad for j in arm_desc.joints])
    if config.limit_margin_rad > 0:  # start inside the margin (mink's limit only slows motion towards it)
        m = config.limit_margin_rad
        q0[arm_qadr] = np.clip(q0[arm_qadr], lo + m, hi - m)
    rng = np.random.default_rng(config.restart_seed)
    best: IKResult | None = None
    for attempt in range(1 + max(0, config.restarts)):
        q_start = q0.copy()
        if attempt > 0:
            q_start[arm_qadr] = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        res = _iterate(mink, model, desc, arm_desc, q_start, p_des, R_des, config)
        if best is None or (res.position_error_m + 0.1 * res.rotation_error_rad
                            < best.position_error_m + 0.1 * best.rotation_error_rad):
            best = res
        if res.converged:
            break
    assert best is not None
    if not best.converged and raise_on_failure:
        _raise_unreachable(robot, arm, p_des, best, config)
    return best


def _raise_unreachable(robot: str, arm: str, p_des: F64, best: IKResult, config: IKConfig) -> None:
    raise UnreachableError(
        f"{robot} {arm} arm cannot reach p = {np.round(p_des, 3).tolist()} m (base frame): "
        f"remaining error {best.position_error_m * 1000:.1f} mm, {np.degrees(best.rotation_error_rad):.1f} deg "
        f"after {1 + config.restarts} attempts",
        hint="move the target inside the arm's workspace or relax the orientation",
    )


@lru_cache(maxsize=4)
def _kinematics(robot: str) -> RobotKinematics:
    return RobotKinematics(robot)


def solve_ik_dls(
    robot: str,
    arm: str,
    p_base_des: ArrayLike,
    R_base_des: ArrayLike | None = None,
    q_init: ArrayLike | None = None,
    config: IKConfig = IKConfig(solver="dls"),
    raise_on_failure: bool = False,
) -> IKResult:
    """Damped least-squares IK of one arm on the robot's kinematic model, base frame.

    Each iteration takes ``dq = J^T (J J^T + lambda^2 I)^-1 e`` with ``e`` the position error [m] stacked
    with ``orientation_cost`` times the rotation-vector error [rad] (``orientation_cost`` is a length:
    metres of position error one radian of orientation error is worth), limits the largest joint change
    to ``dls_max_step_rad`` and clips to the joint limits (less ``limit_margin_rad``); a joint at a
    limit that the step would push further is left out of that step (active set). Restarts as for
    mink (``restarts`` random joint vectors from ``restart_seed``) when the first attempt, from
    ``q_init``, does not converge.

    Args:
        robot: ``"baxter"`` or ``"wam"``.
        arm: arm name.
        p_base_des: target position (3,) [m], robot base frame.
        R_base_des: target orientation (3, 3), base frame (None or ``orientation_cost == 0``: position only).
        q_init: initial joint vector (n,) [rad] of ``arm`` (default: its home).
        config: tolerances, iteration budget, damping, restarts.
        raise_on_failure: raise :class:`UnreachableError` when not converged.
    """
    kin = _kinematics(robot)
    a = kin.description.arm(arm)
    n = len(a.joint_names)
    p_des = check_array(p_base_des, "p_base_des", shape=(3,))
    R_des = None if R_base_des is None else check_array(R_base_des, "R_base_des", shape=(3, 3))
    if config.orientation_cost == 0.0:
        R_des = None
    q0 = np.asarray(a.home_rad if q_init is None else check_array(q_init, "q_init", shape=(n,)), dtype=float)
    lo = np.array([j.lower_rad for j in a.joints]) + config.limit_margin_rad
    hi = np.array([j.upper_rad for j in a.joints]) - config.limit_margin_rad
    rng = np.random.default_rng(config.restart_seed)
    best: IKResult | None = None
    for attempt in range(1 + max(0, config.restarts)):
        start = np.clip(q0, lo, hi) if attempt == 0 else rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
        res = _dls_iterate(kin, a.name, start, lo, hi, p_des, R_des, config)
        if best is None or (res.position_error_m + 0.1 * res.rotation_error_rad
                            < best.position_error_m + 0.1 * best.rotation_error_rad):
            best = res
        if res.converged:
            break
    assert best is not None
    if not best.converged and raise_on_failure:
        _raise_unreachable(robot, arm, p_des, best, config)
    return best


def _dls_iterate(kin: RobotKinematics, arm: str, q0: F64, lo: F64, hi: F64, p_des: F64, R_des: F64 | None,
                 config: IKConfig) -> IKResult:
    w = float(config.orientation_cost)
    lam2 = float(config.dls_damping) ** 2
    rows = 3 if R_des is None else 6
    eye = np.eye(rows)
    q = q0.copy()
    perr = rerr = float("inf")
    it = 0
    for it in range(config.max_iterations + 1):  # noqa: B007
        pose, J6 = kin.tip_pose_and_jacobian(arm, q)
        e_p = p_des - pose.p
        perr = vector_norm(e_p)
        if R_des is None:
            rerr = 0.0
            J, e = J6[:3], e_p
        else:
            e_r = rotation_error(R_des, pose.R)
            rerr = vector_norm(e_r)
            J = np.vstack([J6[:3], w * J6[3:]])
            e = np.concatenate([e_p, w * e_r])
        if perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad:
            break
        if it == config.max_iterations:
            break
        # joints at a limit that the step would push further are taken out of the step (active set), so
        # that the other joints make up for them instead of the iteration stalling against the limit
        free = np.ones(len(q), dtype=bool)
        for _ in range(len(q)):
            Jf = J * free
            dq = Jf.T @ np.linalg.solve(Jf @ Jf.T + lam2 * eye, e)
            pinned = free & (((q <= lo + 1e-9) & (dq < 0)) | ((q >= hi - 1e-9) & (dq > 0)))
            if not pinned.any():
                break
            free &= ~pinned
        step = float(np.max(np.abs(dq)))
        if step > config.dls_max_step_rad:
            dq *= config.dls_max_step_rad / step
        q = np.clip(q + dq, lo, hi)
    ok = perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad
    return IKResult(q, ok, perr, rerr, it)


def _ik_constraints(mink: Any, model: mujoco.MjModel, arm_desc: Any, config: IKConfig) -> tuple[list[Any], list[Any]]:
    """The IK's equality constraints (the other joints frozen) and its configuration limit."""
    arm_dofs = {int(model.jnt_dofadr[model.joint(j).id]) for j in arm_desc.joint_names}
    frozen = [d for d in range(model.nv) if d not in arm_dofs]
    constraints: list[Any] = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else []
    limits: list[Any] = [mink.ConfigurationLimit(model, min_distance_from_limits=config.limit_margin_rad)]
    return constraints, limits


#: per thread: the IK's objects that do not depend on the target or the start (see :func:`_ik_parts`)
_IK_PARTS = threading.local()


def _ik_parts(mink: Any, model: mujoco.MjModel, robot: str, arm_desc: Any,
              config: IKConfig) -> tuple[Any, Any, list[Any], list[Any], _JointLimitQP]:
    """(configuration, posture task, constraints, limits, QP step) of one arm's IK without the arm-distance
    limit, built once per thread, robot, arm, limit margin and posture cost and reused by every attempt.

    Building them took ~1 ms an attempt (``mink.Configuration``'s MjData 0.6 ms, ``ConfigurationLimit``
    0.26 ms, ``PostureTask`` 0.08 ms), as long as a converging solve's iterations. None holds state that
    an attempt leaves behind: the caller resets the configuration's MjData (``mj_resetData``, the state a
    new MjData starts in) and sets the posture target; the limit, the frozen-joint task and the QP step's
    constants depend on the model only (equal results: ``tests/control/test_ik_qp.py``)."""
    cache: dict[tuple[Any, ...], Any] = _IK_PARTS.__dict__.setdefault("cache", {})
    key = (id(model), robot, arm_desc.name, float(config.limit_margin_rad), float(config.posture_cost))
    parts = cache.get(key)
    if parts is None or parts[0].model is not model:
        configuration = mink.Configuration(model)
        posture = mink.PostureTask(model, cost=config.posture_cost)
        constraints, limits = _ik_constraints(mink, model, arm_desc, config)
        parts = cache[key] = (configuration, posture, constraints, limits,
                              _JointLimitQP(configuration, limits, constraints))
    return parts


def _iterate(mink: Any, model: mujoco.MjModel, desc: Any, arm_desc: Any, q0: F64, p_des: F64,
             R_des: F64 | None, config: IKConfig) -> IKResult:
    ori_cost = config.orientation_cost if R_des is not None else 0.0
    task = mink.FrameTask(arm_desc.tip_site, "site", position_cost=1.0, orientation_cost=ori_cost)
    T = np.eye(4)
    T[:3, 3] = p_des
    if R_des is not None:
        T[:3, :3] = R_des
    task.set_target(mink.SE3.from_matrix(T))
    qp: _JointLimitQP | None = None
    if config.min_arm_distance_m is not None and len(desc.arms) == 2:
        configuration = mink.Configuration(model, q0)
        posture = mink.PostureTask(model, cost=config.posture_cost)
        constraints, limits = _ik_constraints(mink, model, arm_desc, config)
        arm_a, arm_b = list(desc.arms)
        limits.append(mink.CollisionAvoidanceLimit(
            model, geom_pairs=[(_arm_geoms(model, arm_a), _arm_geoms(model, arm_b))],
            minimum_distance_from_collisions=config.min_arm_distance_m, collision_detection_distance=0.3))
    else:
        configuration, posture, constraints, limits, qp = _ik_parts(mink, model, desc.name, arm_desc, config)
        # a fresh MjData's state (mj_makeData resets it so), then mink's update: as mink.Configuration(model, q0)
        mujoco.mj_resetData(model, configuration.data)
        configuration.update(q0)
    posture.set_target(q0)
    perr = rerr = float("inf")
    it = 0
    last_check = float("inf")
    for it in range(1, config.max_iterations + 1):  # noqa: B007
        try:
            if qp is not None:
                vel = qp.solve(configuration, [task, posture], config.dt_s, IK_DAMPING)
            else:
                vel = mink.solve_ik(configuration, [task, posture], config.dt_s, "daqp", damping=IK_DAMPING,
                                    limits=limits, constraints=constraints)
        except mink.NoSolutionFound:  # infeasible QP (e.g. limits pinned): a failed attempt, try a restart
            break
        configuration.integrate_inplace(vel, config.dt_s)
        site = configuration.data.site(arm_desc.tip_site)
        perr = vector_norm(site.xpos - p_des)
        rerr = 0.0 if R_des is None else vector_norm(rotation_error(R_des, site.xmat.reshape(3, 3)))
        if perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad:
            break
        if it % 40 == 0:  # stagnation in a local minimum: give the next restart a chance
            score = perr + 0.1 * rerr
            if last_check - score < 1e-4:
                break
            last_check = score
    q = np.array([configuration.q[model.jnt_qposadr[model.joint(j).id]] for j in arm_desc.joint_names])
    ok = perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad
    return IKResult(q, ok, perr, rerr, it)


#: Levenberg-Marquardt damping of the differential IK's QP (mink's ``damping``)
IK_DAMPING = 1e-3


class _JointLimitQP:
    """``mink.solve_ik`` with the DAQP backend for one :class:`mink.ConfigurationLimit` and constant
    equality constraints (``mink.DofFreezingTask``), the same numbers at less cost per iteration.

    ``mink.solve_ik`` rebuilds, at every iteration, what does not change between iterations: the limit's
    inequality matrix ``G`` (its projection rows, stacked), the frozen joints' equality rows ``A`` and
    ``b`` (constant by construction), DAQP's stacked constraint matrix, bounds and senses; it also checks
    the joint limits only to log at debug level (``safety_break=False``) and goes through qpsolvers'
    ``Problem`` checks. Here those are built once (from mink's own functions, at the first iteration)
    and each iteration forms only what depends on the configuration: the objective (mink's
    ``_compute_qp_objective``, unchanged) and the limit's bounds ``h``, from the same
    ``mj_differentiatePos`` calls and products as ``ConfigurationLimit.compute_qp_inequalities``.
    DAQP then gets the arrays qpsolvers' ``daqp_solve_problem`` would pass it, element for element, so
    the velocity is bit for bit mink's (tested, ``tests/control/test_ik_qp.py``).
    """

    def __init__(self, configuration: Any, limits: list[Any], constraints: list[Any]) -> None:
        import importlib

        import mink

        mink_solve = importlib.import_module("mink.solve_ik")  # the module (``mink.solve_ik`` is the function)
        (limit,) = limits
        if not isinstance(limit, mink.ConfigurationLimit) or len(limit._ball_qposadr) > 0 \
                or limit.projection_matrix is None:
            raise InputError("_JointLimitQP: one ConfigurationLimit of hinge/slide joints only")
        self._objective = mink_solve._compute_qp_objective
        self._limit = limit
        ineq = limit.compute_qp_inequalities(configuration, 1.0)
        G = np.asarray(ineq.G, dtype=float)
        A, b = mink_solve._compute_qp_equalities(configuration, constraints)
        self._n_ineq = G.shape[0]
        n_eq = 0 if A is None else A.shape[0]
        # daqp_solve_problem's stacking: inequality rows first, then the equality rows (sense 5)
        self._A_tot = np.empty((self._n_ineq + n_eq, G.shape[1]))
        self._A_tot[: self._n_ineq] = G
        if A is not None:
            self._A_tot[self._n_ineq:] = A
        self._b = b
        self._blower = np.full(self._n_ineq + n_eq, -1e30)
        self._sense = np.zeros(self._n_ineq + n_eq, dtype=np.intc)
        self._sense[self._n_ineq:] = 5
        nv = configuration.model.nv
        self._dq_max = np.empty(nv)
        self._dq_min = np.empty(nv)

    def solve(self, configuration: Any, tasks: list[Any], dt_s: float, damping: float) -> F64:
        """The tangent-space velocity (nv,) mink's ``solve_ik(configuration, tasks, dt_s, "daqp",
        damping=damping, limits=[limit], constraints=...)`` returns; raises ``mink.NoSolutionFound``."""
        import daqp
        import mink

        H, c = self._objective(configuration, tasks, damping)
        lim = self._limit
        q = configuration.q
        mujoco.mj_differentiatePos(m=lim.model, qvel=self._dq_max, dt=1.0, qpos1=q, qpos2=lim.upper)
        mujoco.mj_differentiatePos(m=lim.model, qvel=self._dq_min, dt=1.0, qpos1=lim.lower, qpos2=q)
        n = self._n_ineq // 2
        bupper = np.empty(self._A_tot.shape[0])
        bupper[:n] = lim.gain * self._dq_max[lim.indices]
        bupper[n: 2 * n] = lim.gain * self._dq_min[lim.indices]
        if self._b is not None:
            bupper[2 * n:] = self._b
        x, _, exitflag, _ = daqp.solve(H, c, self._A_tot, bupper, self._blower, self._sense, primal_start=None)
        if not exitflag > 0:
            raise mink.NoSolutionFound("daqp")
        v: F64 = x / dt_s
        return v


def solve_ik_for_robot(robot: Robot, arm: str, p_world_des: ArrayLike, R_world_des: ArrayLike | None = None,
                       config: IKConfig = IKConfig(), raise_on_failure: bool = False) -> IKResult:
    """IK for ``arm`` of any robot-protocol implementation, world-frame target, seeded at the current joints.

    Uses only protocol methods (``base_pose()``, each arm's ``q()``) and the robot's own kinematic model,
    so it runs the same on the MuJoCo, kinematic and real-robot backends. Joint readings a hair outside
    the limits (a servo resting on a limit) are clipped into them, else mink's limit constraint has no
    feasible solution.
    """
    base = robot.base_pose()
    p = base.R.T @ (check_array(p_world_des, "p_world_des", shape=(3,)) - base.p)
    R = None if R_world_des is None else base.R.T @ np.asarray(R_world_des, dtype=float)
    q_init = {name: np.clip(a.q(), a.limits.lower_rad, a.limits.upper_rad) for name, a in robot.arms.items()}
    return solve_ik(robot.name, arm, p, R, q_init=q_init, config=config, raise_on_failure=raise_on_failure)


"""The IK's own QP step (control.ik._JointLimitQP) against mink.solve_ik: the same velocity, bit for bit."""

from __future__ import annotations

import mink
import numpy as np
import pytest

from dressbot.control import ik
from dressbot.control.ik import IKConfig, solve_ik
from dressbot.robots import get_robot
from dressbot.robots.model import robot_model


def _problem(robot: str, arm: str, rng: np.random.Generator, orientation: bool, margin: float):
    model = robot_model(robot)
    desc = get_robot(robot)
    a = desc.arm(arm)
    q = np.zeros(model.nq)
    for other in desc.arms.values():
        for jn, v in zip(other.joint_names, other.home_rad, strict=True):
            q[model.jnt_qposadr[model.joint(jn).id]] = v
    for j in a.joints:  # random joints, a few inside the limit margin (bounds of either sign)
        adr = model.jnt_qposadr[model.joint(j.name).id]
        q[adr] = rng.uniform(j.lower_rad + 0.005, j.upper_rad - 0.005)
    configuration = mink.Configuration(model, q)
    task = mink.FrameTask(a.tip_site, "site", position_cost=1.0, orientation_cost=1.0 if orientation else 0.0)
    T = np.eye(4)
    T[:3, 3] = rng.uniform(-0.8, 0.8, 3) + [0.6, 0.0, 0.3]
    task.set_target(mink.SE3.from_matrix(T))
    posture = mink.PostureTask(model, cost=1e-3)
    posture.set_target(q)
    dofs = {int(model.jnt_dofadr[model.joint(j).id]) for j in a.joint_names}
    frozen = [d for d in range(model.nv) if d not in dofs]
    constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else []
    limits = [mink.ConfigurationLimit(model, min_distance_from_limits=margin)]
    return configuration, [task, posture], limits, constraints


@pytest.mark.parametrize(("robot", "arm"), [("baxter", "left"), ("baxter", "right"), ("wam", "arm")])
def test_the_qp_step_gives_mink_s_velocity_bit_for_bit(robot: str, arm: str) -> None:
    rng = np.random.default_rng(7)
    checked = infeasible = 0
    for k in range(60):
        configuration, tasks, limits, constraints = _problem(robot, arm, rng, k % 2 == 0, 0.01 * (k % 3))
        qp = ik._JointLimitQP(configuration, limits, constraints)
        for _ in range(3):  # a few iterations on the same problem (the cached parts reused)
            try:
                ref = mink.solve_ik(configuration, tasks, 0.05, "daqp", damping=ik.IK_DAMPING, limits=limits,
                                    constraints=constraints)
            except mink.NoSolutionFound:
                with pytest.raises(mink.NoSolutionFound):
                    qp.solve(configuration, tasks, 0.05, ik.IK_DAMPING)
                infeasible += 1  # with a margin, the grippers' joints at 0 lie outside it while frozen
                break
            got = qp.solve(configuration, tasks, 0.05, ik.IK_DAMPING)
            assert got.tobytes() == ref.tobytes()
            checked += 1
            configuration.integrate_inplace(ref, 0.05)
    assert checked >= 60


def test_solve_ik_converges_as_before() -> None:
    res = solve_ik("baxter", "left", [0.7, 0.3, 0.2], config=IKConfig())
    assert res.converged and res.position_error_m <= 1e-3


def _reference_iterate(mink_, model, desc, arm_desc, q0, p_des, R_des, config):  # noqa: ANN001, ANN202
    """``control.ik._iterate`` as it was before the QP step and the reused objects: fresh mink objects per
    attempt and ``mink.solve_ik`` at every iteration."""
    configuration = mink_.Configuration(model, q0)
    task = mink_.FrameTask(arm_desc.tip_site, "site", position_cost=1.0,
                           orientation_cost=config.orientation_cost if R_des is not None else 0.0)
    T = np.eye(4)
    T[:3, 3] = p_des
    if R_des is not None:
        T[:3, :3] = R_des
    task.set_target(mink_.SE3.from_matrix(T))
    posture = mink_.PostureTask(model, cost=config.posture_cost)
    posture.set_target(q0)
    arm_dofs = {int(model.jnt_dofadr[model.joint(j).id]) for j in arm_desc.joint_names}
    frozen = [d for d in range(model.nv) if d not in arm_dofs]
    constraints = [mink_.DofFreezingTask(model, dof_indices=frozen)] if frozen else []
    limits = [mink_.ConfigurationLimit(model, min_distance_from_limits=config.limit_margin_rad)]
    perr = rerr = float("inf")
    it = 0
    last_check = float("inf")
    for it in range(1, config.max_iterations + 1):  # noqa: B007
        try:
            vel = mink_.solve_ik(configuration, [task, posture], config.dt_s, "daqp", damping=1e-3, limits=limits,
                                 constraints=constraints)
        except mink_.NoSolutionFound:
            break
        configuration.integrate_inplace(vel, config.dt_s)
        site = configuration.data.site(arm_desc.tip_site)
        perr = float(np.linalg.norm(site.xpos - p_des))
        rerr = 0.0 if R_des is None else float(np.linalg.norm(ik.rotation_error(R_des, site.xmat.reshape(3, 3))))
        if perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad:
            break
        if it % 40 == 0:
            score = perr + 0.1 * rerr
            if last_check - score < 1e-4:
                break
            last_check = score
    q = np.array([configuration.q[model.jnt_qposadr[model.joint(j).id]] for j in arm_desc.joint_names])
    ok = perr <= config.position_tolerance_m and rerr <= config.rotation_tolerance_rad
    return ik.IKResult(q, ok, perr, rerr, it)


def test_solve_ik_gives_the_results_of_fresh_mink_objects_and_mink_solve_ik(monkeypatch: pytest.MonkeyPatch) -> None:
    """Reused per-thread objects and the QP step: every result (joints, errors, iterations) as before,
    over targets that converge, need restarts, or are out of reach; with and without orientation."""
    rng = np.random.default_rng(3)
    R_down = np.diag([1.0, -1.0, -1.0])
    cases = []
    for k in range(14):
        robot, arm = (("baxter", "left"), ("baxter", "right"), ("wam", "arm"))[k % 3]
        p = rng.uniform([0.2, -0.8, -0.3], [1.3, 0.8, 0.9])  # some beyond reach
        cfg = IKConfig(max_iterations=80, restarts=2, limit_margin_rad=0.01 * (k % 2))
        cases.append((robot, arm, p, R_down if k % 2 else None, cfg))
    got = [solve_ik(r, a, p, R, config=c) for r, a, p, R, c in cases]
    monkeypatch.setattr(ik, "_iterate", _reference_iterate)
    ref = [solve_ik(r, a, p, R, config=c) for r, a, p, R, c in cases]
    assert any(not g.converged for g in ref) and any(g.converged for g in ref)
    for g, r in zip(got, ref, strict=True):
        assert g.q_rad.tobytes() == r.q_rad.tobytes()
        assert (g.converged, g.position_error_m, g.rotation_error_rad, g.iterations) == \
            (r.converged, r.position_error_m, r.rotation_error_rad, r.iterations)

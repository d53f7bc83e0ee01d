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

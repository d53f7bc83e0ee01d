"""Jacobians, resolved-rate convergence, hybrid force/position settling, safety stop, determinism."""

import numpy as np
import pytest

from dressbot.control import HybridForcePosition, ResolvedRateController, applied_force_world
from dressbot.core.errors import SafetyStop
from dressbot.sim import SceneBuilder

BAXTER_Q = (-0.3, -0.6, -0.4, 1.6, 0.3, 0.6, 0.2)


#: the sensed estimate with the robot's model exact (joint-torque noise kept): the controller tests check the
#: controllers, not the model error (tests/sim/test_sensed_wrench.py does)
EXACT_MODEL = {"friction_nm": 0.0, "gravity_error_fraction": 0.0}


def _world(**safety):
    from dressbot.control import WrenchEstimatorConfig

    b = SceneBuilder()
    b.add_robot("baxter", pos=(0.0, 0.0, 0.93))
    b.wrench = WrenchEstimatorConfig(**EXACT_MODEL)
    if safety:
        from dressbot.control import SafetyConfig

        b.safety = SafetyConfig(**safety)
    return b.build(seed=7)


def test_jacobian_matches_finite_differences():
    w = _world()
    arm = w.arm("left")
    q0 = np.array(BAXTER_Q)
    arm.set_q(q0)
    J = arm.jacobian()
    eps = 1e-6
    p0, R0 = arm.tip_pose()
    for i in range(7):
        q = q0.copy()
        q[i] += eps
        arm.set_q(q)
        p1, R1 = arm.tip_pose()
        np.testing.assert_allclose((p1 - p0) / eps, J[:3, i], atol=1e-5)
        dR = R1 @ R0.T
        omega = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2 * eps)
        np.testing.assert_allclose(omega, J[3:, i], atol=1e-5)


def test_resolved_rate_error_decays_exponentially():
    w = _world()
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    p0, R0 = arm.tip_pose()
    target = p0 + np.array([0.04, -0.06, 0.05])
    K = 2.0
    ctl = ResolvedRateController(gain_per_s=K)
    e0 = np.linalg.norm(target - p0)
    dt = 0.004
    errs = []
    for _ in range(250):  # 1 s
        arm.command_joint_velocities(ctl.command(arm, target, R0))
        w.step(2)
        errs.append(np.linalg.norm(arm.tip_pose().p - target))
    t = dt * (np.arange(len(errs)) + 1)
    model = e0 * np.exp(-K * t)
    # the position servo adds a small lag; the decay must follow exp(-K t) within 20 % of e0 and converge
    assert np.max(np.abs(np.array(errs) - model)) < 0.2 * e0
    assert errs[-1] < 0.2 * e0


def test_hybrid_force_position_settles_at_desired_force():
    w = _world(force_limit_n=100.0)
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    p0, R0 = arm.tip_pose()
    R_local = np.eye(3)  # local frame = world axes; z up
    wall_z = p0[2] + 0.02  # a contact surface 2 cm above, stiffness k
    k = 500.0
    ctl = HybridForcePosition(gain_position_per_s=2.0, gain_force_m_per_n_s=0.01)
    f_d = 4.0
    forces = []
    for _ in range(600):  # 3 s at 200 Hz
        p, R = arm.tip_pose()
        pen = p[2] - wall_z
        arm.set_external_force([0.0, 0.0, -k * pen] if pen > 0 else [0.0, 0.0, 0.0])
        f_app = applied_force_world(arm.estimated_wrench())
        qd = ctl.command(arm.jacobian(), p, R, R_local, p0, f_app, f_d, R0)
        arm.command_joint_velocities(qd)
        w.step(2)
        forces.append(k * max(arm.tip_pose().p[2] - wall_z, 0.0))
    assert abs(np.mean(forces[-100:]) - f_d) < 0.5
    assert abs(arm.tip_pose().p[0] - p0[0]) < 0.005


def test_force_limit_trips_safety_stop_and_latches():
    w = _world(force_limit_n=10.0)
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    arm.set_external_force([0.0, 0.0, -25.0])
    w.step(5)
    with pytest.raises(SafetyStop) as exc:
        arm.command_joint_velocities(np.full(7, 0.1))
    assert exc.value.reason == "force_limit"
    q_stop = arm.q()
    with pytest.raises(SafetyStop):
        arm.command_joint_velocities(np.full(7, 0.1))
    w.step(50)
    assert np.max(np.abs(arm.q() - q_stop)) < 0.01
    assert w.safety_monitors["baxter"].events[0].reason == "force_limit"


def test_velocity_limits_scale_commands():
    w = _world()
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    applied = arm.command_joint_velocities(np.array([3.0, 0, 0, 0, 0, 0, 8.0]))
    assert abs(applied[0]) <= 1.5 + 1e-9 and abs(applied[6]) <= 4.0 + 1e-9
    assert applied[6] / applied[0] == pytest.approx(8.0 / 3.0)


def test_user_abort_stops_every_arm():
    w = _world()
    w.safety_monitors["baxter"].request_stop("user_abort", "button")
    for name in ("left", "right"):
        with pytest.raises(SafetyStop) as exc:
            w.arm(name).command_joint_velocities(np.zeros(7))
        assert exc.value.reason == "user_abort"


def test_workspace_box_stops_motion():
    w = _world(workspace_min=(-2.0, -2.0, 1.5), workspace_max=(2.0, 2.0, 3.0))
    with pytest.raises(SafetyStop) as exc:
        w.arm("left").command_joint_velocities(np.zeros(7))
    assert exc.value.reason == "workspace"


def test_trajectory_is_deterministic_by_seed():
    def run(seed):
        b = SceneBuilder().add_robot("baxter", pos=(0, 0, 0.93))
        from dressbot.control import WrenchEstimatorConfig

        b.wrench = WrenchEstimatorConfig(torque_noise_nm=0.5, median_window=5)
        w = b.build(seed=seed)
        arm = w.arm("right")
        arm.set_external_force([1.0, 2.0, 3.0])
        out = []
        for k in range(50):
            arm.command_joint_velocities(np.sin(np.arange(7) + k * 0.1) * 0.2)
            w.step(5)
            out.append(np.concatenate([arm.q(), arm.estimated_wrench()]))
        return np.array(out)

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_wrench_estimate_recovers_applied_force():
    from dressbot.control import WrenchEstimatorConfig

    b = SceneBuilder().add_robot("baxter", pos=(0, 0, 0.93))
    b.wrench = WrenchEstimatorConfig(torque_noise_nm=0.0, **EXACT_MODEL)
    w = b.build()
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    arm.set_external_force([2.0, -3.0, 5.0])
    w.step(2)  # 4 ms: no 100 Hz sensor sample has fallen due yet
    np.testing.assert_allclose(arm.estimated_wrench(), 0.0)
    w.step(3)  # 10 ms
    # the torques were applied through J at the start of the step and mapped back through J after it; the
    # arm yields a little under the load within the 10 ms (a few mN of error here)
    np.testing.assert_allclose(arm.estimated_wrench()[:3], [2.0, -3.0, 5.0], atol=5e-3)


def test_median_filter_rejects_force_spikes():
    from dressbot.control import WrenchEstimatorConfig

    b = SceneBuilder().add_robot("baxter", pos=(0, 0, 0.93))
    b.wrench = WrenchEstimatorConfig(torque_noise_nm=0.0, median_window=5, **EXACT_MODEL)
    w = b.build()
    arm = w.arm("left")
    arm.set_q(BAXTER_Q)
    arm.set_external_force([0.0, 0.0, 3.0])
    for _ in range(5):
        w.step(5)
        arm.estimated_wrench()
    arm.set_external_force([0.0, 0.0, 60.0])  # a one-sample spike
    w.step(5)
    arm.set_external_force([0.0, 0.0, 3.0])
    assert arm.estimated_wrench()[2] < 3.1  # the median of 5 ignores one outlier
    w.step(5)
    assert abs(arm.estimated_wrench()[2] - 3.0) < 1e-3


def test_speed_caps_bound_the_task_space_command():
    ctl = ResolvedRateController(gain_per_s=5.0, max_linear_speed_m_s=0.1, max_angular_speed_rad_s=0.3)
    v = ctl.twist(np.array([1.0, 0.0, 0.0]), np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0.0]]), np.zeros(3), np.eye(3))
    assert np.linalg.norm(v[:3]) == pytest.approx(0.1)
    assert np.linalg.norm(v[3:]) == pytest.approx(0.3)
    np.testing.assert_allclose(v[3:] / np.linalg.norm(v[3:]), [1.0, 0.0, 0.0], atol=1e-9)  # direction kept


def test_median_filter_equals_the_median_of_the_last_window_samples():
    from dressbot.control import MedianFilter, deadband

    rng = np.random.default_rng(5)
    xs = rng.normal(size=(30, 6))
    f = MedianFilter(5)
    for i, x in enumerate(xs):
        np.testing.assert_allclose(f.update(x), np.median(xs[max(0, i - 4) : i + 1], axis=0))
    np.testing.assert_allclose(deadband([0.5, -2.0, 1.0], 1.0), [0.0, -1.0, 0.0])


def test_median_filter_equals_numpy_median_of_the_window() -> None:
    from dressbot.control.filters import MedianFilter

    rng = np.random.default_rng(3)
    for window in (1, 2, 3, 4, 15, 16):  # odd and even windows, and the filling phase (even counts)
        f, seen = MedianFilter(window), []
        for _ in range(60):
            x = rng.normal(size=6) * 10.0 ** rng.integers(-3, 3)
            seen.append(x)
            assert np.array_equal(f.update(x), np.median(np.array(seen[-window:]), axis=0))

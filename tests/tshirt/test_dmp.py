"""Seed 001 DMP (eqs. (1)-(8)): reproduction, generalisation, no start jump, agreement with solve_ivp."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dressbot.core.errors import InputError
from dressbot.planning.dmp import DMPParams, PositionDMP, QuaternionDMP, phase


def _demo(n: int = 801, tau: float = 8.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, tau, n)
    u = t / tau
    mj = 10 * u**3 - 15 * u**4 + 6 * u**5
    x = np.c_[0.3 * mj + 0.05 * np.sin(np.pi * mj), -0.1 * mj, 0.02 * np.sin(2 * np.pi * mj) + 0.2 * mj]
    return t, x


def _ivp(dmp: PositionDMP, x0: np.ndarray, g: np.ndarray, t_eval: np.ndarray) -> np.ndarray:
    """Independent solution of eqs. (1)-(5) as one first-order system in (x, v, s)."""
    K, D, tau, alpha = dmp.params.K, dmp.params.damping, dmp.tau_s_, dmp.params.alpha
    d = x0.shape[0]

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        x, v, s = z[:d], z[d : 2 * d], z[2 * d]
        f = dmp.forcing([s])[0]
        vd = (K * (g - x) - D * v - K * (g - x0) * s + K * f) / tau  # eq. (1)
        return np.r_[v / tau, vd, -alpha * s / tau]  # eqs. (2), (5)

    sol = solve_ivp(rhs, (0.0, tau), np.r_[x0, np.zeros(d), 1.0], t_eval=t_eval, rtol=1e-10, atol=1e-12)
    return sol.y[:d].T


def test_reproduces_demonstration_within_5_mm():
    t, x = _demo()
    dmp = PositionDMP().fit(t, x)
    r = dmp.rollout(dt_s=0.01)
    assert np.max(np.linalg.norm(r.x - x[: len(r.t_s)], axis=1)) < 5e-3


@pytest.mark.parametrize("critical", [True, False])
def test_rollout_agrees_with_solve_ivp(critical):
    t, x = _demo()
    params = DMPParams() if critical else DMPParams(D=30.0)
    dmp = PositionDMP(params).fit(t, x)
    x0 = x[0] + np.array([0.02, 0.0, 0.03])
    g = x[-1] + np.array([0.1, 0.05, -0.1])
    integrator = "closed_form" if critical else "library"
    r = dmp.rollout(x0=x0, g=g, dt_s=0.01, integrator=integrator)
    ref = _ivp(dmp, x0, g, r.t_s)
    tol = 1e-7 if critical else 2e-3  # closed form is exact up to quadrature; library RK4 at dt = 10 ms
    assert np.max(np.abs(r.x - ref)) < tol


def test_library_and_closed_form_agree():
    t, x = _demo()
    dmp = PositionDMP().fit(t, x)
    a = dmp.rollout(g=x[-1] + 0.1, integrator="closed_form")
    b = dmp.rollout(g=x[-1] + 0.1, integrator="library")
    assert np.max(np.abs(a.x - b.x)) < 2e-3


def test_reaches_new_goal_and_start():
    t, x = _demo()
    dmp = PositionDMP().fit(t, x)
    g = x[-1] + np.array([-0.2, 0.15, 0.1])
    x0 = x[0] + np.array([0.05, -0.05, 0.0])
    r = dmp.rollout(x0=x0, g=g, run_s=3 * dmp.tau_s_)
    np.testing.assert_allclose(r.x[0], x0)
    assert np.linalg.norm(r.x[-1] - g) < 1e-3  # after 3 tau the system has settled


def test_smooth_scaling_term_avoids_start_jump():
    """With K(g - x0)s the initial acceleration does not depend on the goal change (no spike)."""
    t, x = _demo()
    dmp = PositionDMP().fit(t, x)
    base = dmp.rollout(dt_s=0.005)
    moved = dmp.rollout(g=x[-1] + np.array([0.3, -0.3, 0.3]), dt_s=0.005)
    acc_base = np.gradient(base.xd, base.t_s, axis=0)
    acc_moved = np.gradient(moved.xd, moved.t_s, axis=0)
    # at t = 0 eq. (1) gives K(g-x0) - K(g-x0) = 0 spring force, whatever g is
    assert np.max(np.abs(acc_moved[0] - acc_base[0])) < 0.05
    # and the goal change only appears gradually: early velocities stay close
    assert np.max(np.abs(moved.xd[:10] - base.xd[:10])) < 0.02


def test_phase_decreases_monotonically_to_exp_minus_alpha():
    s = phase(np.linspace(0, 5, 100), 5.0, 4.0)
    assert s[0] == 1.0 and np.all(np.diff(s) < 0)
    assert s[-1] == pytest.approx(np.exp(-4.0))


def test_weights_in_paper_scaling_match_library():
    """w_paper = w_lib / K: the library's own imitation gives K times our least-squares weights."""
    from movement_primitives.dmp import DMP

    t, x = _demo(n=401)
    p = DMPParams(n_basis=15, smoothing_s=0.0)  # the library differentiates the raw samples
    ours = PositionDMP(p).fit(t, x)
    lib = ours.to_library()
    lib_fit = DMP(3, execution_time=ours.tau_s_, n_weights_per_dim=15, smooth_scaling=True,
                  alpha_y=p.damping, beta_y=p.K / p.damping)
    lib_fit.forcing_term = lib.forcing_term
    lib_fit.imitate(t, x)
    np.testing.assert_allclose(lib_fit.forcing_term.weights_ / p.K, ours.weights_, rtol=1e-6, atol=1e-9)


def test_lwr_regression_also_reproduces():
    t, x = _demo()
    dmp = PositionDMP(DMPParams(regression="lwr", n_basis=50)).fit(t, x)
    r = dmp.rollout()
    assert np.max(np.linalg.norm(r.x - x[: len(r.t_s)], axis=1)) < 0.02


def test_dict_round_trip():
    t, x = _demo()
    dmp = PositionDMP().fit(t, x)
    back = PositionDMP.from_dict(dmp.to_dict())
    np.testing.assert_allclose(back.rollout().x, dmp.rollout().x)


@pytest.mark.parametrize(
    ("t", "x", "msg"),
    [
        (np.arange(3.0), np.zeros((3, 2)), "at least 4"),
        (np.array([0.0, 1.0, 1.0, 2.0]), np.zeros((4, 2)), "strictly increasing"),
        (np.arange(5.0), np.zeros((4, 2)), "rows"),
        (np.arange(5.0), np.full((5, 2), np.nan), "non-finite"),
    ],
)
def test_fit_rejects_bad_demonstrations(t, x, msg):
    with pytest.raises(InputError, match=msg):
        PositionDMP().fit(t, x)


def test_bad_params_rejected():
    with pytest.raises(InputError, match="n_basis"):
        PositionDMP(DMPParams(n_basis=1)).fit(*_demo())
    with pytest.raises(InputError, match="critical damping"):
        PositionDMP(DMPParams(D=3.0)).fit(*_demo()).rollout()


def test_quaternion_dmp_reproduces_orientation():
    t = np.linspace(0, 4, 201)
    ang = 0.5 * (t / 4) ** 2
    q = np.c_[np.cos(ang / 2), np.zeros_like(t), np.sin(ang / 2), np.zeros_like(t)]
    p = np.c_[t * 0.1, np.zeros_like(t), np.zeros_like(t)]
    qd = QuaternionDMP(DMPParams(n_basis=20)).fit(t, p, q)
    _, P, Q = qd.rollout(dt_s=0.02)
    dots = np.abs(np.sum(Q[-1] * q[-1]))
    assert 2 * np.arccos(min(1.0, dots)) < 0.02  # final orientation within 0.02 rad
    assert np.linalg.norm(P[-1] - p[-1]) < 0.01


def test_quaternion_dmp_on_noisy_orientations_has_no_transient():
    """Regression: recorded orientation noise, differentiated twice, made a 25 deg swing after the start."""
    rng = np.random.default_rng(4)
    t = np.linspace(0, 8, 801)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (len(t), 1)) + np.c_[np.zeros(len(t)), rng.normal(0, 0.005, (len(t), 3))]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    qd = QuaternionDMP().fit(t, np.zeros((len(t), 3)), q)
    _, _, Q = qd.rollout(dt_s=0.01)
    angle = 2 * np.arccos(np.clip(np.abs(Q[:, 0]), 0, 1))
    assert np.max(angle) < np.radians(3.0)


def test_planning_package_import_is_light():
    import subprocess
    import sys

    code = ("import sys, dressbot.planning, dressbot.planning.dmp; "
            "print(int('movement_primitives' in sys.modules), int('scipy.integrate' in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", "0"]  # the library and scipy load on first use

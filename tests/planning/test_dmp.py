"""Seed 001 DMP (eqs. (1)-(8)): reproduction, generalisation, no start jump, agreement with solve_ivp,
the previous implementation's numbers, and movement_primitives through its public API only."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dressbot.core.errors import InputError
from dressbot.planning.dmp import DMPParams, PositionDMP, QuaternionDMP, phase

EPS = float(np.finfo(float).eps)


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


def _gram_condition(dmp: PositionDMP, t: np.ndarray) -> float:
    s = phase(t - t[0], dmp.tau_s_, dmp.params.alpha)
    psi = np.exp(-dmp.widths_[:, None] * (s[None, :] - dmp.centers_[:, None]) ** 2)
    X = psi / psi.sum(axis=0) * s
    return float(np.linalg.cond(X @ X.T))


def test_weights_in_paper_scaling_match_library():
    """w_paper = w_lib / K: the library's own imitation (public API) gives K times our least-squares weights."""
    from movement_primitives.dmp import DMP

    t, x = _demo(n=401)
    p = DMPParams(n_basis=15, smoothing_s=0.0)  # the library differentiates the raw samples
    ours = PositionDMP(p).fit(t, x)
    lib_fit = DMP(3, execution_time=ours.tau_s_, n_weights_per_dim=15, smooth_scaling=True,
                  alpha_y=p.damping, beta_y=p.K / p.damping)
    lib_fit.imitate(t, x)
    # Both solve the same normal equations from targets and design matrices that differ by a few ulps
    # (its finite differences are gradient(y) / gradient(t), its alpha = -log(0.01) is one ulp from
    # log(100)): the weights then differ by at most ~cond(X X^T) times that relative perturbation.
    tol = 16 * EPS * _gram_condition(ours, t) * float(np.max(np.abs(ours.weights_)))
    np.testing.assert_allclose(lib_fit.get_weights().reshape(3, 15) / p.K, ours.weights_, rtol=0, atol=tol)


def _previous_fit_weights(t: np.ndarray, x: np.ndarray, p: DMPParams) -> np.ndarray:
    """The fit as the previous implementation computed it, written out from the equations.

    It took the basis from movement_primitives' private ``ForcingTerm`` (centres at the phase of the times
    ``i * tau / (n - 1)``, widths ``-log(overlap) / (c_{i+1} - c_i)^2``, the last repeated) and solved
    eq. (8) with its private ``ridge_regression`` (pseudo-inverse of the regularised Gram matrix) on the
    targets ``K f_target`` of eq. (6), from the Savitzky-Golay-smoothed demonstration.
    """
    from scipy.signal import savgol_filter

    t = t - t[0]
    tau = float(t[-1])
    if p.smoothing_s > 0:
        win = int(round(p.smoothing_s / float(np.median(np.diff(t))))) | 1
        x = savgol_filter(x, win, 3, axis=0, mode="interp")
    xd = np.gradient(x, t, axis=0)
    xd[-1] = 0.0
    xdd = np.gradient(xd, t, axis=0)
    xdd[-1] = 0.0
    K, D = p.K, p.damping
    s = np.exp(-p.alpha * t / tau)
    f_target = (D * tau * xd + tau * tau * xdd) / K - (x[-1] - x) + (x[-1] - x[0]) * s[:, None]  # eq. (6)
    n = int(p.n_basis)
    step = tau / (n - 1)
    c = np.array([math.exp(-p.alpha * (i * step) / tau) for i in range(n)])
    h = np.empty(n)
    h[:-1] = -math.log(p.overlap) / np.diff(c) ** 2
    h[-1] = h[-2]
    psi = np.exp(-h[:, None] * (s[None, :] - c[:, None]) ** 2)
    X = psi / psi.sum(axis=0) * s  # eq. (3): f(s) = sum_i w_i psi_i s / sum_i psi_i
    W_lib = (np.linalg.pinv(X @ X.T + p.regularization * np.eye(n)) @ X @ (K * f_target)).T
    return W_lib / K


@pytest.mark.parametrize("params", [DMPParams(), DMPParams(n_basis=15, regularization=1e-3, smoothing_s=0.0)])
def test_fit_and_rollout_keep_the_previous_numbers(params):
    """The move to movement_primitives' public API changes no number: weights and rollout as before."""
    t, x = _demo()
    ours = PositionDMP(params).fit(t, x)
    prev_w = _previous_fit_weights(t, x, params)
    # the basis centres are computed with different roundings (i / (n - 1) vs (i tau / (n - 1)) / tau):
    # a few ulps of the design matrix, amplified by at most cond(X X^T) in the normal equations
    w_tol = 16 * EPS * _gram_condition(ours, t) * float(np.max(np.abs(prev_w)))
    np.testing.assert_allclose(ours.weights_, prev_w, rtol=0, atol=w_tol)
    prev = PositionDMP.from_dict({**ours.to_dict(), "weights": prev_w.tolist()})
    x0, g = x[0] + np.array([0.02, 0.0, 0.03]), x[-1] + np.array([0.1, 0.05, -0.1])
    a = ours.rollout(x0=x0, g=g)
    b = prev.rollout(x0=x0, g=g)
    # eqs. (1)-(2) are linear in f with impulse response (t / tau^2) e^{-w t}, whose integral times K is 1:
    # |dx| <= max |df| <= max |dw| (plus the same quadrature's rounding on numbers of size ~1)
    bound = float(np.max(np.abs(ours.weights_ - prev_w))) + 1e-13
    assert float(np.max(np.abs(a.x - b.x))) <= bound


def test_skill_files_of_the_previous_format_load():
    """A learned DMP as the previous version wrote it (the JSON format is unchanged; older files have no
    smoothing_s) loads, rolls out from its x0 and settles on its g."""
    text = """{"params": {"K": 156.25, "D": 25.0, "alpha": 4.605170185988092, "n_basis": 4, "overlap": 0.8,
               "regression": "least_squares", "regularization": 0.0},
               "tau_s": 2.0, "x0": [0.1, -0.2], "g": [0.4, 0.1],
               "weights": [[0.5, -0.2, 0.1, 0.0], [0.0, 0.3, -0.1, 0.05]]}"""
    dmp = PositionDMP.from_dict(json.loads(text))
    assert dmp.params.smoothing_s == 0.0 and dmp.n_dims == 2
    r = dmp.rollout(run_s=6.0)
    np.testing.assert_allclose(r.x[0], [0.1, -0.2])
    assert np.linalg.norm(r.x[-1] - [0.4, 0.1]) < 1e-3
    back = dmp.to_dict()
    assert set(back) == {"params", "tau_s", "x0", "g", "weights"}
    np.testing.assert_array_equal(back["weights"], json.loads(text)["weights"])


def test_library_conversion_uses_only_its_own_basis():
    t, x = _demo(n=401)
    lib = PositionDMP(DMPParams(n_basis=12)).fit(t, x).to_library()
    assert lib.get_weights().shape == (3 * 12,)
    with pytest.raises(InputError, match="overlap"):
        PositionDMP(DMPParams(overlap=0.5)).fit(t, x).rollout(integrator="library")
    with pytest.raises(InputError, match="alpha"):
        PositionDMP(DMPParams(alpha=3.0)).fit(t, x).to_library()


def test_no_private_movement_primitives_module_is_used():
    import ast
    from pathlib import Path

    import dressbot.planning.dmp as mod

    tree = ast.parse(Path(mod.__file__).read_text())
    names = [n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    names += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    assert not [m for m in names if m.startswith("movement_primitives") and "._" in m]
    attrs = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert not attrs & {"forcing_term", "forcing_term_pos", "forcing_term_rot", "int_dt", "dt_"}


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


@pytest.mark.parametrize("n, window_s", [(801, 0.5), (120, 0.25), (9, 0.5)])
def test_smoothing_equals_scipys_savgol_filter_in_interp_mode(n: int, window_s: float) -> None:
    """The cached operators give what ``savgol_filter(..., mode="interp")`` gives, to rounding: the
    interior is the same convolution, the edges the same least-squares polynomial (a pseudo-inverse of
    a window-sized Vandermonde matrix instead of lstsq per call: ~1e-15 relative on O(1) data)."""
    from scipy.signal import savgol_filter

    from dressbot.planning.dmp import _smooth

    g = np.random.default_rng(3)
    t = np.linspace(0.0, 8.0, n)
    x = np.column_stack([np.sin(t), np.cos(2 * t), t / 8]) + g.normal(0, 0.01, (n, 3))
    win = int(round(window_s / float(np.median(np.diff(t))))) | 1
    y = _smooth(t, x, window_s)
    if 5 <= win <= n:
        np.testing.assert_allclose(y, savgol_filter(x, win, 3, axis=0, mode="interp"), rtol=0, atol=1e-12)
        assert not np.array_equal(y, x)
    else:
        np.testing.assert_array_equal(y, x)

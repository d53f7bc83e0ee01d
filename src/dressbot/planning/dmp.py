"""Dynamic Movement Primitives in the notation of seed 001 (eqs. (1)-(8)).

Seed 001, §3.1 (after Pastor et al. 2009, "smooth scaling"):

.. math::

    \\tau \\dot v = K (g - x) - D v - K (g - x_0) s + K f(s)            \\quad (1)

    \\tau \\dot x = v                                                    \\quad (2)

    f(s) = \\frac{\\sum_i w_i \\psi_i(s)}{\\sum_i \\psi_i(s)} s,\\quad
    \\psi_i(s) = \\exp(-h_i (s - c_i)^2)                                 \\quad (3), (4)

    \\tau \\dot s = -\\alpha s,\\quad s(0) = 1                            \\quad (5)

    f_{target}(s) = \\frac{D v + \\tau \\dot v}{K} - (g - x) + (g - x_0) s  \\quad (6)

and the weights minimise :math:`J = \\sum_s (f_{target}(s) - f(s))^2` (8).

The fit is written here in the paper's notation (eqs. (6)-(8)); :mod:`movement_primitives` is used only
through its public API (``DMP``, ``CartesianDMP``: ``imitate``, ``set_weights``/``get_weights``,
``configure``, ``open_loop``). ``DMP(..., smooth_scaling=True)`` is the same transformation system with
``alpha_y = D``, ``beta_y = K / D`` and ``execution_time = tau``; its weights carry the factor K:
``w_paper = w_lib / K``. The basis layout is the library's (centres at the phase of equally spaced
times, widths from the overlap at the next centre; phase ``z = exp(-alpha t / tau)``), so a fitted DMP
with the library's alpha = ln 100 and overlap 0.8 (the defaults) converts to a library ``DMP`` by
``set_weights``. Two integrators give the rollout:

* ``"closed_form"`` (default, fast): for critical damping ``D = 2 sqrt(K)`` eq. (1)-(2) is
  ``x'' + 2 w x' + w^2 x = u(t)`` with ``w = sqrt(K) / tau`` and a known input
  ``u = K (g - (g - x_0) s + f(s)) / tau^2`` (the forcing term depends on time only, through s), so the
  exact solution is the homogeneous part plus the convolution of u with the impulse response
  ``t e^{-w t}``; the convolution integrals are evaluated by cumulative Simpson quadrature, vectorised
  over time and dimensions.
* ``"library"``: :meth:`movement_primitives.dmp.DMP.open_loop` (RK4, Cython), for any damping (with the
  library's basis: alpha = ln 100, overlap 0.8).

Both agree with an independent ``scipy.integrate.solve_ivp`` solution of eqs. (1)-(5)
(``tests/planning/test_dmp.py``).

The orientation DMP (:class:`QuaternionDMP`) wraps :class:`movement_primitives.dmp.CartesianDMP`
(Ude et al. 2014 quaternion DMP with the same K, D, alpha and smooth scaling).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_choice, check_positive
from dressbot.core.errors import InputError

F64 = NDArray[np.float64]

Regression = Literal["least_squares", "lwr"]
Integrator = Literal["closed_form", "library"]

#: default stiffness K [1]: the value of Ijspeert et al. 2013 / movement_primitives
#: (alpha_y = 25, beta_y = 6.25 -> K = alpha_y beta_y); seed 001 gives no number.
DEFAULT_K = 156.25
#: default phase gain alpha: s(tau) = 0.01 (movement_primitives' choice); seed 001 gives no number.
DEFAULT_ALPHA = math.log(100.0)
#: basis overlap of movement_primitives' ``DMP`` (fixed there; the only one its public API offers)
LIBRARY_OVERLAP = 0.8


@dataclass(frozen=True)
class DMPParams:
    """Parameters of a discrete DMP in seed 001's notation.

    Attributes:
        K: spring constant of eq. (1) [1] (time is normalised by tau).
        D: damping of eq. (1) [1]; ``None`` means critical damping ``D = 2 sqrt(K)`` (seed 001: "D ...
            chosen in a way such that system is critically damped").
        alpha: phase gain of eq. (5) [1]; s(tau) = exp(-alpha).
        n_basis: number of Gaussian basis functions psi_i of eq. (4).
        overlap: value of psi_i at the neighbouring centre; sets the widths h_i (movement_primitives).
        regression: ``"least_squares"`` (global minimum of J, eq. (8)) or ``"lwr"`` (locally weighted
            regression, one weighted fit per basis function, Schaal & Atkeson).
        regularization: ridge coefficient of the least-squares fit [1] (0: plain least squares).
        smoothing_s: Savitzky-Golay window (cubic) applied to the demonstration before the derivatives
            of eq. (7) [s]; 0 disables. Differentiating recorded poses twice amplifies sensor noise
            (seed 001's demonstration "is noisy due to sensor noise"); the paper does not say how it
            differentiates.
    """

    K: float = DEFAULT_K
    D: float | None = None
    alpha: float = DEFAULT_ALPHA
    n_basis: int = 30
    overlap: float = 0.8
    regression: Regression = "least_squares"
    regularization: float = 0.0
    smoothing_s: float = 0.5

    def validate(self) -> None:
        check_positive(self.K, "DMPParams.K")
        if self.D is not None:
            check_positive(self.D, "DMPParams.D")
        check_positive(self.alpha, "DMPParams.alpha")
        if int(self.n_basis) != self.n_basis or self.n_basis < 2:
            raise InputError(f"DMPParams.n_basis: expected an integer >= 2, got {self.n_basis!r}")
        if not 0.0 < self.overlap < 1.0:
            raise InputError(f"DMPParams.overlap: expected a number in (0, 1), got {self.overlap!r}")
        check_choice(self.regression, "DMPParams.regression", ("least_squares", "lwr"))
        check_positive(self.regularization, "DMPParams.regularization", strict=False)
        check_positive(self.smoothing_s, "DMPParams.smoothing_s", strict=False)

    @property
    def damping(self) -> float:
        """D of eq. (1): the given value or critical damping ``2 sqrt(K)``."""
        return 2.0 * math.sqrt(self.K) if self.D is None else float(self.D)

    @property
    def critically_damped(self) -> bool:
        return abs(self.damping - 2.0 * math.sqrt(self.K)) <= 1e-12 * max(1.0, self.damping)


class DMPRollout(NamedTuple):
    """A rolled-out DMP trajectory.

    Attributes:
        t_s: (n,) time from the start [s].
        x: (n, d) position [m] (or the demonstration's unit).
        xd: (n, d) velocity dx/dt [m/s].
        s: (n,) phase of eq. (5) [1].
    """

    t_s: F64
    x: F64
    xd: F64
    s: F64


def phase(t_s: ArrayLike, tau_s: float, alpha: float) -> F64:
    """Seed 001, eq. (5) solved: ``s(t) = exp(-alpha t / tau)``, (n,) [1]."""
    return np.exp(-alpha * np.asarray(t_s, dtype=float) / tau_s)


def basis_parameters(n_basis: int, overlap: float, alpha: float) -> tuple[F64, F64]:
    """Centres ``c_i`` and widths ``h_i`` of the Gaussians of eq. (4), in movement_primitives' layout.

    The centres are the phases (eq. (5)) of ``n_basis`` equally spaced times from 0 to tau, so
    ``c_0 = 1`` and ``c_{n-1} = exp(-alpha)``; each width makes ``psi_i(c_{i+1}) = overlap``, and the last
    one repeats the previous width. Independent of tau.

    Returns:
        centres (n_basis,) and widths (n_basis,) in phase units.
    """
    centers = np.array([math.exp(-alpha * (i / (n_basis - 1))) for i in range(n_basis)])
    widths = np.empty(n_basis)
    widths[:-1] = -math.log(overlap) / np.diff(centers) ** 2
    widths[-1] = widths[-2]
    return centers, widths


def _ridge_regression(design: F64, targets: F64, regularization: float) -> F64:
    """Ridge regression ``W = ((X X^T + lambda I)^+ X Y)^T`` on the normal equations.

    The same formula as movement_primitives' ``imitate`` (pseudo-inverse of the regularised Gram
    matrix), so fitted weights keep their numbers; ``design`` (n_basis, n), ``targets`` (n, d) ->
    (d, n_basis).
    """
    gram = design @ design.T + regularization * np.eye(design.shape[0])
    # (X Y) first: an (n_basis, d) product instead of an (n_basis, n) one before the right-hand side
    return np.asarray((np.linalg.pinv(gram) @ (design @ targets)).T, dtype=float)


def _library_basis(params: DMPParams) -> bool:
    """Whether ``params`` use the basis movement_primitives' ``DMP`` builds (alpha = ln 100, overlap 0.8)."""
    from movement_primitives.dmp import canonical_system_alpha

    lib_alpha = canonical_system_alpha(0.01, 1.0, 0.0)
    return abs(params.alpha - lib_alpha) <= 1e-12 * lib_alpha and params.overlap == LIBRARY_OVERLAP


def _basis(s: F64, centers: F64, widths: F64) -> F64:
    """Normalised basis activations psi_i / sum psi (eqs. (3)-(4)), (n_basis, n)."""
    psi = np.exp(-widths[:, None] * (s[None, :] - centers[:, None]) ** 2)
    return psi / psi.sum(axis=0, keepdims=True)


@functools.lru_cache(maxsize=16)
def _savgol_operators(window: int, order: int) -> tuple[F64, F64, F64]:
    """The linear operators of a Savitzky-Golay filter with scipy's ``mode="interp"``: the interior
    coefficients (``scipy.signal.savgol_coeffs``) and, for the first and the last ``window // 2``
    samples, the matrices that fit a polynomial of ``order`` to the first / last ``window`` samples and
    evaluate it there (what ``savgol_filter`` does with a least-squares fit per call). Cached per window."""
    from scipy.signal import savgol_coeffs

    half = window // 2
    i = np.arange(window, dtype=float)
    V = np.vander(i, order + 1)  # (window, order + 1)
    fit = np.linalg.pinv(V)  # polynomial coefficients from the window's samples
    left = V[:half] @ fit  # (half, window)
    right = V[window - half:] @ fit
    return np.asarray(savgol_coeffs(window, order), dtype=float), left, right


def _smooth(t_s: F64, x: F64, window_s: float) -> F64:
    """Cubic Savitzky-Golay smoothing of (n, d) samples over ``window_s`` [s] (uniform sampling assumed):
    ``scipy.signal.savgol_filter(x, window, 3, axis=0, mode="interp")`` with its operators cached
    (equal to it to rounding, ``tests/planning/test_dmp.py``)."""
    if window_s <= 0:
        return x
    from scipy.ndimage import convolve1d

    dt = float(np.median(np.diff(t_s)))
    win = int(round(window_s / dt)) | 1  # odd
    if win < 5 or win > x.shape[0]:
        return x
    coeffs, left, right = _savgol_operators(win, 3)
    y = np.asarray(convolve1d(x, coeffs, axis=0, mode="constant"), dtype=float)
    half = win // 2
    y[:half] = left @ x[:win]
    y[x.shape[0] - half:] = right @ x[x.shape[0] - win:]
    return y


def _derivatives(t_s: F64, x: F64) -> tuple[F64, F64]:
    """Velocity and acceleration by central differences (eq. (7)), final velocity/acceleration 0.

    The same finite differences as movement_primitives' ``determine_forces`` (numpy.gradient), vectorised.
    """
    xd = np.gradient(x, t_s, axis=0)
    xd[-1] = 0.0
    xdd = np.gradient(xd, t_s, axis=0)
    xdd[-1] = 0.0
    return xd, xdd


class PositionDMP:
    """A multi-dimensional position DMP (one independent DMP of eqs. (1)-(5) per axis).

    scikit-learn style: ``__init__`` stores the parameters, :meth:`fit` learns from one demonstration
    and sets the fitted attributes (ending in ``_``), :meth:`rollout` generalises to a new start/goal.

    Args:
        params: :class:`DMPParams` (paper notation).

    Attributes:
        tau_s_: duration of the demonstration, the temporal scaling tau of eqs. (1)-(5) [s].
        x0_: (d,) demonstrated start x_0.
        g_: (d,) demonstrated goal g.
        weights_: (d, n_basis) w_i of eq. (3) in the paper's scaling (the forcing term is K f).
        centers_: (n_basis,) c_i of eq. (4) in phase units.
        widths_: (n_basis,) h_i of eq. (4).
        fit_rmse_: (d,) RMS of f_target - f over the demonstration samples (the square root of J / n).
    """

    def __init__(self, params: DMPParams | None = None) -> None:
        self.params = params if params is not None else DMPParams()

    # ------------------------------------------------------------------ learning (eqs. (6)-(8))
    def fit(self, t_s: ArrayLike, x: ArrayLike) -> PositionDMP:
        """Learn the forcing term from one demonstration.

        Args:
            t_s: (n,) strictly increasing sample times [s].
            x: (n, d) demonstrated positions.

        Returns:
            self.

        Raises:
            InputError: fewer than 4 samples, non-increasing time, NaN, wrong shapes.
        """
        self.params.validate()
        t = check_array(t_s, "t_s", shape=(None,))
        X = check_array(x, "x", shape=(None, None))
        if X.shape[0] != t.shape[0]:
            raise InputError(f"x: expected {t.shape[0]} rows to match t_s, got {X.shape[0]}")
        if t.shape[0] < 4:
            raise InputError(f"t_s: need at least 4 samples to estimate accelerations, got {t.shape[0]}")
        if not np.all(np.diff(t) > 0):
            raise InputError("t_s: sample times must be strictly increasing")
        t = t - t[0]
        p = self.params
        K, D = p.K, p.damping
        tau = float(t[-1])
        X = _smooth(t, X, p.smoothing_s)
        xd, xdd = _derivatives(t, X)
        v = tau * xd  # eq. (2): v = tau x'
        vd = tau * xdd  # v' = tau x''
        x0, g = X[0].copy(), X[-1].copy()
        s = phase(t, tau, p.alpha)
        # seed 001, eq. (6): f_target = (D v + tau v') / K - (g - x) + (g - x0) s
        f_target = (D * v + tau * vd) / K - (g - X) + (g - x0) * s[:, None]
        centers, widths = basis_parameters(int(p.n_basis), p.overlap, p.alpha)
        phi = _basis(s, centers, widths)  # (n_basis, n)
        design = phi * s[None, :]  # f(s) = sum_i w_i phi_i(s) s  (eq. (3))
        if p.regression == "least_squares":
            # eq. (8), ridge regression on the targets scaled as movement_primitives scales them (K f_target,
            # so w_lib = K w_paper and a regularisation coefficient means the same in both)
            weights = _ridge_regression(design, K * f_target, p.regularization) / K
        else:
            # locally weighted regression (one weighted least-squares fit per Gaussian): the classic
            # approximation of eq. (8), w_i = sum s psi_i f_t / sum s^2 psi_i
            psi = np.exp(-widths[:, None] * (s[None, :] - centers[:, None]) ** 2)
            num = psi @ (s[:, None] * f_target)  # (n_basis, d)
            den = psi @ (s * s) + p.regularization
            weights = (num / den[:, None]).T
        self.tau_s_ = tau
        self.x0_ = x0
        self.g_ = g
        self.weights_ = np.asarray(weights, dtype=float)
        self.centers_ = centers
        self.widths_ = widths
        f_fit = (self.weights_ @ phi).T * s[:, None]
        self.fit_rmse_ = np.sqrt(np.mean((f_target - f_fit) ** 2, axis=0))
        return self

    def _check_fitted(self) -> None:
        if not hasattr(self, "weights_"):
            raise InputError("PositionDMP: not fitted; call fit(t_s, x) or load a learned DMP first")

    @property
    def n_dims(self) -> int:
        self._check_fitted()
        return int(self.weights_.shape[0])

    def forcing(self, s: ArrayLike) -> F64:
        """Forcing term f(s) of eq. (3) (without the K factor), (n, d)."""
        self._check_fitted()
        sv = np.atleast_1d(np.asarray(s, dtype=float))
        return (self.weights_ @ _basis(sv, self.centers_, self.widths_)).T * sv[:, None]

    # ------------------------------------------------------------------ generalisation
    def rollout(
        self,
        x0: ArrayLike | None = None,
        g: ArrayLike | None = None,
        tau_s: float | None = None,
        dt_s: float = 0.01,
        integrator: Integrator = "closed_form",
        run_s: float | None = None,
    ) -> DMPRollout:
        """Integrate eqs. (1)-(5) from ``x0`` to ``g`` (defaults: the demonstration's) with zero start velocity.

        Args:
            x0: (d,) new start x_0.
            g: (d,) new goal g.
            tau_s: new duration tau [s] (default: the demonstration's).
            dt_s: output sample period [s].
            integrator: ``"closed_form"`` (exact for critical damping, vectorised) or ``"library"``
                (movement_primitives RK4).
            run_s: how long to integrate [s] (default tau; longer lets the system settle on g).

        Returns:
            DMPRollout sampled at ``0, dt_s, ..., run_s``.
        """
        self._check_fitted()
        d = self.n_dims
        start = self.x0_ if x0 is None else check_array(x0, "x0", shape=(d,))
        goal = self.g_ if g is None else check_array(g, "g", shape=(d,))
        tau = self.tau_s_ if tau_s is None else check_positive(tau_s, "tau_s")
        dt = check_positive(dt_s, "dt_s")
        check_choice(integrator, "integrator", ("closed_form", "library"))
        if integrator == "closed_form" and not self.params.critically_damped:
            raise InputError(
                "integrator: 'closed_form' needs critical damping (D = 2 sqrt(K))",
                hint="use integrator='library' for other damping",
            )
        run = tau if run_s is None else check_positive(run_s, "run_s")
        n = int(math.floor(run / dt + 1e-9)) + 1
        t = np.arange(n, dtype=np.float64) * np.float64(dt)
        if integrator == "library":
            return self._rollout_library(start, goal, tau, dt, t)
        return self._rollout_closed_form(start, goal, tau, t)

    def _rollout_closed_form(self, x0: F64, g: F64, tau: float, t: F64) -> DMPRollout:
        from scipy.integrate import cumulative_simpson

        p = self.params
        K = p.K
        w = math.sqrt(K) / tau  # eigenvalue magnitude of x'' + 2 w x' + w^2 x = u
        s = phase(t, tau, p.alpha)
        f = self.forcing(s)  # (n, d)
        # eq. (1)-(2) divided by tau^2: x'' + (D / tau) x' + (K / tau^2) x = u(t)
        u = (K / tau**2) * (g[None, :] - (g - x0)[None, :] * s[:, None] + f)
        ew = np.exp(w * t)[:, None]
        d = u.shape[1]
        integrands = np.concatenate([ew * u, t[:, None] * ew * u], axis=1)  # both integrals in one pass
        dt = float(t[1] - t[0]) if t.shape[0] > 1 else 1.0  # uniform samples (rollout builds them so)
        ii = cumulative_simpson(integrands, dx=dt, axis=0, initial=0.0)
        i1, i2 = ii[:, :d], ii[:, d:]
        emw = np.exp(-w * t)[:, None]
        tt = t[:, None]
        # homogeneous part with x(0) = x0, x'(0) = 0: (x0 + w x0 t) e^{-w t}
        x = (x0[None, :] * (1.0 + w * tt)) * emw + emw * (tt * i1 - i2)
        xd = (-w * w * x0[None, :] * tt) * emw + emw * ((1.0 - w * tt) * i1 + w * i2)
        return DMPRollout(t, x, xd, s)

    def _rollout_library(self, x0: F64, g: F64, tau: float, dt: float, t: F64) -> DMPRollout:
        lib = self.to_library(tau, dt_s=dt)
        lib.configure(start_y=x0, goal_y=g)
        t_lib, y = lib.open_loop(run_t=float(t[-1]))
        n = min(t.shape[0], len(t_lib))
        y = np.asarray(y[:n], dtype=float)
        yd = np.gradient(y, t[:n], axis=0)
        return DMPRollout(t[:n], y, yd, phase(t[:n], tau, self.params.alpha))

    def to_library(self, tau_s: float | None = None, dt_s: float = 0.01) -> Any:
        """An equivalent :class:`movement_primitives.dmp.DMP` (alpha_y = D, beta_y = K/D, w_lib = K w).

        Built through the library's public API (``set_weights``, ``configure``), which offers only its own
        basis: ``params.alpha`` must be ln 100 and ``params.overlap`` 0.8 (the defaults).

        Raises:
            InputError: other alpha or overlap.
        """
        from movement_primitives.dmp import DMP

        self._check_fitted()
        p = self.params
        if not _library_basis(p):
            raise InputError(
                f"DMPParams: movement_primitives' DMP has alpha = ln 100 and overlap = {LIBRARY_OVERLAP}; "
                f"got alpha = {p.alpha!r}, overlap = {p.overlap!r}",
                hint="use integrator='closed_form', or the default alpha and overlap",
            )
        tau = self.tau_s_ if tau_s is None else tau_s
        lib = DMP(
            self.n_dims, execution_time=tau, dt=dt_s, n_weights_per_dim=int(p.n_basis),
            smooth_scaling=True, alpha_y=p.damping, beta_y=p.K / p.damping,
        )
        lib.set_weights((p.K * self.weights_).ravel())
        lib.configure(start_y=self.x0_, goal_y=self.g_)
        return lib

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable learned state (parameters, tau, x0, g, weights in paper scaling)."""
        self._check_fitted()
        p = self.params
        return {
            "params": {"K": p.K, "D": p.damping, "alpha": p.alpha, "n_basis": int(p.n_basis),
                       "overlap": p.overlap, "regression": p.regression, "regularization": p.regularization,
                       "smoothing_s": p.smoothing_s},
            "tau_s": self.tau_s_,
            "x0": self.x0_.tolist(),
            "g": self.g_.tolist(),
            "weights": self.weights_.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], name: str = "dmp") -> PositionDMP:
        """Inverse of :meth:`to_dict`; validates every field."""
        try:
            pd = dict(data["params"])
            params = DMPParams(
                K=float(pd["K"]), D=float(pd["D"]), alpha=float(pd["alpha"]), n_basis=int(pd["n_basis"]),
                overlap=float(pd["overlap"]), regression=pd["regression"],
                regularization=float(pd["regularization"]), smoothing_s=float(pd.get("smoothing_s", 0.0)),
            )
            tau = float(data["tau_s"])
            x0 = data["x0"]
            g = data["g"]
            w = data["weights"]
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            field = f" field {exc}" if isinstance(exc, KeyError) else ""
            raise InputError(f"{name}: malformed learned DMP{field} ({type(exc).__name__}: {exc})") from None
        try:
            params.validate()
        except InputError as exc:
            raise InputError(f"{name}.params: {exc}") from None
        dmp = cls(params)
        x0a = check_array(x0, f"{name}.x0", shape=(None,))
        dmp.x0_ = x0a
        dmp.g_ = check_array(g, f"{name}.g", shape=(x0a.shape[0],))
        dmp.weights_ = check_array(w, f"{name}.weights", shape=(x0a.shape[0], params.n_basis))
        dmp.tau_s_ = check_positive(tau, f"{name}.tau_s")
        dmp.centers_, dmp.widths_ = basis_parameters(int(params.n_basis), params.overlap, params.alpha)
        dmp.fit_rmse_ = np.full(x0a.shape[0], np.nan)
        return dmp


@dataclass
class QuaternionDMP:
    """Pose DMP (position + unit quaternion ``(w, x, y, z)``) on :class:`movement_primitives.dmp.CartesianDMP`.

    The orientation part is the quaternion DMP of Ude et al. 2014 with seed 001's K, D, alpha and
    smooth scaling (the option seed 001 §5 names as future work).

    Attributes:
        params: DMP parameters (shared by position and orientation).
    """

    params: DMPParams = field(default_factory=DMPParams)

    def fit(self, t_s: ArrayLike, p: ArrayLike, q_wxyz: ArrayLike) -> QuaternionDMP:
        """Learn from poses: ``t_s`` (n,), positions (n, 3), unit quaternions (n, 4) (w, x, y, z)."""
        from movement_primitives.dmp import CartesianDMP

        self.params.validate()
        t = check_array(t_s, "t_s", shape=(None,))
        P = check_array(p, "p", shape=(t.shape[0], 3))
        Q = check_array(q_wxyz, "q_wxyz", shape=(t.shape[0], 4))
        Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
        # keep the quaternion sign continuous (q and -q are the same rotation)
        flip = np.cumprod(np.where(np.sum(Q[1:] * Q[:-1], axis=1) < 0, -1.0, 1.0))
        Q[1:] *= flip[:, None]
        t = t - t[0]
        pr = self.params
        # the same pre-smoothing as PositionDMP (eq. (7) differentiates twice); quaternion components
        # of a sign-continuous, slowly varying rotation are smoothed and renormalised
        P = _smooth(t, P, pr.smoothing_s)
        Q = _smooth(t, Q, pr.smoothing_s)
        Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
        lib = CartesianDMP(
            execution_time=float(t[-1]), dt=float(np.median(np.diff(t))), n_weights_per_dim=int(pr.n_basis),
            smooth_scaling=True, alpha_y=pr.damping, beta_y=pr.K / pr.damping,
        )
        lib.imitate(t, np.hstack([P, Q]), regularization_coefficient=pr.regularization)
        self.lib_ = lib
        self.tau_s_ = float(t[-1])
        self.p0_, self.q0_ = P[0].copy(), Q[0].copy()
        self.pg_, self.qg_ = P[-1].copy(), Q[-1].copy()
        return self

    def rollout(
        self,
        p0: ArrayLike | None = None,
        q0: ArrayLike | None = None,
        pg: ArrayLike | None = None,
        qg: ArrayLike | None = None,
        dt_s: float = 0.01,
    ) -> tuple[F64, F64, F64]:
        """Roll out to a new start/goal pose; returns ``t_s`` (n,), positions (n, 3), quaternions (n, 4)."""
        if not hasattr(self, "lib_"):
            raise InputError("QuaternionDMP: not fitted; call fit(t_s, p, q_wxyz) first")
        start = np.hstack([self.p0_ if p0 is None else check_array(p0, "p0", shape=(3,)),
                           self.q0_ if q0 is None else check_array(q0, "q0", shape=(4,))])
        goal = np.hstack([self.pg_ if pg is None else check_array(pg, "pg", shape=(3,)),
                          self.qg_ if qg is None else check_array(qg, "qg", shape=(4,))])
        from movement_primitives.dmp import CartesianDMP

        dt = check_positive(dt_s, "dt_s")
        pr = self.params
        # a library DMP at the output period, with the fitted weights; the Euler sub-step of its quaternion
        # integrator is half that period (its default, 1 ms, costs 10x more for a 10 ms period; the error
        # stays below 1e-3 rad for tau of seconds)
        lib = CartesianDMP(
            execution_time=self.tau_s_, dt=dt, n_weights_per_dim=int(pr.n_basis), int_dt=0.5 * dt,
            smooth_scaling=True, alpha_y=pr.damping, beta_y=pr.K / pr.damping,
        )
        lib.set_weights(self.lib_.get_weights())
        lib.configure(start_y=start, goal_y=goal)
        t, Y = lib.open_loop()
        Q = Y[:, 3:] / np.linalg.norm(Y[:, 3:], axis=1, keepdims=True)
        return np.asarray(t, dtype=float), np.asarray(Y[:, :3], dtype=float), Q

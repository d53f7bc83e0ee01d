"""Figueiredo-Jain unsupervised learning of Gaussian mixtures (seed 003, ref. [15]).

M. A. T. Figueiredo and A. K. Jain, "Unsupervised learning of finite mixture models", IEEE TPAMI
24(3):381-396, 2002.  The estimator starts with ``k_max`` components spread over the data and runs
component-wise EM (CEM^2) on the minimum-message-length (MML) criterion

    L(theta) = N/2 sum_{m: a_m > 0} log(n a_m / 12) + k_nz/2 log(n / 12) + k_nz (N + 1) / 2
               - log p(X | theta)

where ``N = d + d (d + 1) / 2`` is the number of free parameters of one full-covariance component and
``k_nz`` the number of components with non-zero weight.  The MML M-step for the weights,

    a_m = max(0, sum_i w_im - N/2) / sum_j max(0, sum_i w_ij - N/2),

annihilates components that are not supported by enough data.  When CEM^2 converges, the weakest
component is removed and CEM^2 restarts, down to ``k_min``; the mixture with the lowest ``L`` wins.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, DensityMixin
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted, validate_data

from dressbot.core.errors import InputError
from dressbot.core.rng import make_rng

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

__all__ = ["FigueiredoJainGMM"]


class _InputTypeError(InputError, TypeError):
    """Bad input of the wrong type (scikit-learn's convention is a TypeError, e.g. a dict in X)."""


class _NotFitted(InputError, NotFittedError):
    """The model is used before ``fit`` (scikit-learn's ``NotFittedError`` and dressbot's ``InputError``)."""


def _checked_data(estimator: BaseEstimator, X: ArrayLike, reset: bool, min_samples: int = 1) -> F64:
    """scikit-learn's ``validate_data`` (2-D finite float array; on ``reset`` it records ``n_features_in_``,
    otherwise it checks it), its errors turned into dressbot errors that name ``X``."""
    try:
        out: F64 = validate_data(estimator, X, reset=reset, dtype=np.float64, ensure_min_samples=min_samples)
    except TypeError as exc:
        raise _InputTypeError(f"X: {exc}") from None
    except ValueError as exc:
        raise InputError(f"X: {exc}", hint="X is (n_samples, n_features); reshape 1-D data with X.reshape(-1, 1)"
                         if "Reshape" in str(exc) else None) from None
    return out


def _log_gauss(X: F64, mean: F64, cov: F64) -> F64:
    """log N(x | mean, cov) for each row of ``X`` (n, d) -> (n,)."""
    return _log_gauss_centred_t((X - mean).T, cov)


def _log_gauss_centred_t(DT: F64, cov: F64) -> F64:
    """log N(x | mean, cov) from the centred samples transposed, ``DT = (X - mean).T`` (d, n) -> (n,)."""
    d = DT.shape[0]
    try:
        L = np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        return np.full(DT.shape[1], -np.inf)
    z = np.empty_like(DT)
    for i in range(d):  # forward substitution L z = DT, row by row (d is small; no LAPACK call per component)
        r = DT[i].copy()
        for j in range(i):
            r -= L[i, j] * z[j]
        z[i] = r / L[i, i]
    maha = np.einsum("ij,ij->j", z, z)
    logdet = 2.0 * float(np.sum(np.log(np.diag(L))))
    out: F64 = -0.5 * (d * math.log(2.0 * math.pi) + logdet + maha)
    return out


#: largest exponent the incremental mixture sum lets a row reach before it rebases (exp(700) ~ 1e304)
EXP_SAFE = 700.0


class FigueiredoJainGMM(DensityMixin, BaseEstimator):
    """Gaussian mixture whose number of components is chosen by the Figueiredo-Jain MML algorithm.

    A scikit-learn density estimator (``BaseEstimator`` gives ``get_params``/``set_params``/``clone``;
    ``sklearn.utils.estimator_checks.check_estimator`` passes, ``tests/usermodel/test_fj_gmm.py``):
    ``__init__`` stores parameters, ``fit`` validates and returns ``self``, fitted attributes end in ``_``.
    Bad input raises :class:`~dressbot.core.errors.InputError` (a ``ValueError``, as scikit-learn expects).

    Args:
        k_min: smallest number of components considered (>= 1).
        k_max: number of components the algorithm starts with (>= k_min).
        tol: relative change of the MML cost below which CEM^2 is converged [-].
        max_iter: cap on CEM^2 sweeps per number of components.
        reg_covar: added to the covariance diagonals for numerical stability [data unit^2].
        init_scale: initial covariances are ``init_scale * trace(cov(X)) / d * I`` (the paper's code
            uses a tenth of the mean variance).
        random_state: seed or ``np.random.Generator`` choosing the initial means among the samples.

    Attributes:
        n_components_: selected number of components K.
        weights_: (K,) mixing probabilities pi_k, summing to 1.
        means_: (K, d) component means.
        covariances_: (K, d, d) full covariances.
        mml_: MML cost of the selected mixture [nats].
        mml_path_: list of (k_nz, MML) after each CEM^2 convergence, from k_max downwards.
        n_iter_: total CEM^2 sweeps.
        n_features_in_: d.
    """

    def __init__(
        self,
        k_min: int = 1,
        k_max: int = 10,
        tol: float = 1e-4,
        max_iter: int = 1000,
        reg_covar: float = 1e-9,
        init_scale: float = 0.1,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.k_min = k_min
        self.k_max = k_max
        self.tol = tol
        self.max_iter = max_iter
        self.reg_covar = reg_covar
        self.init_scale = init_scale
        self.random_state = random_state

    # fitting -----------------------------------------------------------------------------------
    def _validate(self, X: ArrayLike) -> F64:
        if not (isinstance(self.k_min, int | np.integer) and self.k_min >= 1):
            raise InputError(f"k_min: expected an integer >= 1, got {self.k_min!r}")
        if not (isinstance(self.k_max, int | np.integer) and self.k_max >= self.k_min):
            raise InputError(f"k_max: expected an integer >= k_min ({self.k_min}), got {self.k_max!r}")
        if not (self.tol > 0):
            raise InputError(f"tol: expected > 0, got {self.tol!r}")
        Xc = _checked_data(self, X, reset=True, min_samples=max(2, int(self.k_min)))
        n, d = Xc.shape
        npar = d + d * (d + 1) / 2
        if n < npar / 2 + 1:
            raise InputError(f"X: {n} samples are too few for one {d}-D full-covariance Gaussian")
        return Xc

    def fit(self, X: ArrayLike, y: Any = None) -> FigueiredoJainGMM:
        """Estimate the mixture from samples.

        Args:
            X: (n, d) samples.
            y: ignored (scikit-learn API).

        Returns:
            self, with the fitted attributes set.

        Raises:
            InputError: bad ``X`` or parameters.
        """
        Xc = self._validate(X)
        rng = make_rng(self.random_state)
        n, d = Xc.shape
        npar = d + d * (d + 1) / 2  # N: free parameters of one full-covariance component
        k = int(min(self.k_max, n))
        reg = self.reg_covar * np.eye(d)

        # initialisation (paper §5.2): means at random samples, common spherical covariance
        idx = rng.choice(n, size=k, replace=False)
        means = Xc[idx].copy()
        var0 = max(float(np.trace(np.atleast_2d(np.cov(Xc.T)))) / d, 1e-12)
        covs = np.repeat((self.init_scale * var0 * np.eye(d))[None], k, axis=0)
        weights = np.full(k, 1.0 / k)
        alive = np.ones(k, dtype=bool)

        # log N(x_i | m), one row per component (rows of annihilated components are unused); rows, not
        # columns, so that the reductions over components run along the fast axis
        XT = np.ascontiguousarray(Xc.T)  # (d, n): the per-component sums below run over contiguous rows
        logdens = np.empty((k, n))
        for m in range(k):
            logdens[m] = _log_gauss(Xc, means[m], covs[m])

        # The mixture density per sample is kept as U = sum_m w_m P_m with P_m = exp(log N_m - shift) and a
        # per-sample shift (the largest live log-density when last refreshed), so that one component's update
        # costs one exp over its row and one weights @ P product instead of a log-sum-exp over all rows; the
        # shift is refreshed (a full log-sum-exp's worth) whenever a row would overflow or every term of a
        # sample underflow. Posteriors and the log-likelihood follow exactly: post_m = w_m P_m / U,
        # log L = sum(log U + shift).
        shift = np.zeros(n)
        P = np.zeros((k, n))
        U = np.zeros(n)

        def refresh() -> None:
            live = np.flatnonzero(alive)
            np.max(logdens[live], axis=0, out=shift)
            shift[~np.isfinite(shift)] = 0.0
            P[:] = 0.0
            P[live] = np.exp(logdens[live] - shift)

        def update_row(m: int) -> None:
            """Component ``m``'s log-density changed (or it died): its row of P, then the mixture U."""
            if not alive[m]:
                P[m] = 0.0
            elif float(np.max(logdens[m] - shift)) > EXP_SAFE:
                refresh()
            else:
                np.exp(logdens[m] - shift, out=P[m])
            np.dot(weights, P, out=U)
            if not float(np.min(U)) > 0.0:  # every term of some sample underflowed: rebase
                refresh()
                np.dot(weights, P, out=U)

        def posterior(m: int) -> F64:
            return weights[m] * P[m] / U

        def loglik() -> float:
            with np.errstate(divide="ignore"):
                return float(np.sum(np.log(U) + shift))

        def mml(loglik: float) -> float:
            knz = int(alive.sum())
            w = weights[alive]
            return float(npar / 2 * np.sum(np.log(n * w / 12.0)) + knz / 2 * math.log(n / 12.0)
                         + knz * (npar + 1) / 2 - loglik)

        best: tuple[float, F64, F64, F64] | None = None
        path: list[tuple[int, float]] = []
        total_iter = 0
        refresh()
        np.dot(weights, P, out=U)
        while True:
            cost = mml(loglik())
            for _ in range(self.max_iter):  # CEM^2 sweeps over the live components
                total_iter += 1
                for m in np.flatnonzero(alive).tolist():
                    wm = posterior(m)
                    sw = float(np.sum(wm))
                    # ref. [15], eq. (17): MML weight update; a weight that reaches 0 annihilates m
                    weights[m] = max(0.0, sw - npar / 2) / n
                    if weights[m] <= 0.0:
                        alive[m] = False
                        if not alive.any():
                            raise InputError("X: every mixture component was annihilated; too few samples")
                    else:
                        mu = XT @ wm / sw
                        DT = XT - mu[:, None]
                        means[m] = mu
                        covs[m] = (DT * wm) @ DT.T / sw + reg
                        logdens[m] = _log_gauss_centred_t(DT, covs[m])
                    weights[~alive] = 0.0
                    weights /= weights.sum()
                    update_row(m)
                new_cost = mml(loglik())
                converged = abs(new_cost - cost) < self.tol * abs(cost)
                cost = new_cost
                if converged:
                    break
            k_nz = int(alive.sum())
            path.append((k_nz, cost))
            log.debug("FJ: k_nz=%d MML=%.4f", k_nz, cost)
            if best is None or cost < best[0]:
                best = (cost, weights[alive].copy(), means[alive].copy(), covs[alive].copy())
            if k_nz <= self.k_min:
                break
            # annihilate the weakest component and run CEM^2 again with one fewer
            live = np.flatnonzero(alive)
            weakest = int(live[np.argmin(weights[live])])
            alive[weakest] = False
            weights[~alive] = 0.0
            weights /= weights.sum()
            update_row(weakest)

        assert best is not None
        self.mml_, self.weights_, self.means_, self.covariances_ = best
        self.n_components_ = int(self.weights_.shape[0])
        self.mml_path_ = path
        self.n_iter_ = total_iter
        self.n_features_in_ = d
        return self

    # inference ---------------------------------------------------------------------------------
    def _check_fitted(self, X: ArrayLike) -> F64:
        try:
            check_is_fitted(self, "means_")
        except NotFittedError:
            raise _NotFitted("FigueiredoJainGMM: call fit(X) before using the model") from None
        return _checked_data(self, X, reset=False)

    def _log_weighted(self, X: F64) -> F64:
        cols = [math.log(w) + _log_gauss(X, mu, c)
                for w, mu, c in zip(self.weights_, self.means_, self.covariances_, strict=True)]
        return np.stack(cols, axis=1)

    def score_samples(self, X: ArrayLike) -> F64:
        """Log density log p(x) of each sample, (n,) [nats]."""
        lw = self._log_weighted(self._check_fitted(X))
        mx = lw.max(axis=1, keepdims=True)
        out: F64 = (np.log(np.sum(np.exp(lw - mx), axis=1, keepdims=True)) + mx)[:, 0]
        return out

    def score(self, X: ArrayLike, y: Any = None) -> float:
        """Mean log-likelihood per sample [nats] (scikit-learn API)."""
        return float(np.mean(self.score_samples(X)))

    def predict_proba(self, X: ArrayLike) -> F64:
        """Posterior responsibilities, (n, K)."""
        lw = self._log_weighted(self._check_fitted(X))
        lw -= lw.max(axis=1, keepdims=True)
        p = np.exp(lw)
        out: F64 = p / p.sum(axis=1, keepdims=True)
        return out

    def predict(self, X: ArrayLike) -> NDArray[np.int64]:
        """Most probable component of each sample, (n,) ints in [0, K)."""
        return np.argmax(self.predict_proba(X), axis=1).astype(np.int64)

    def fit_predict(self, X: ArrayLike, y: Any = None) -> NDArray[np.int64]:
        """``fit(X)`` then ``predict(X)``."""
        return self.fit(X).predict(X)

    def sample(self, n_samples: int, random_state: int | np.random.Generator | None = None) -> F64:
        """Draw (n_samples, d) samples from the fitted mixture."""
        try:
            check_is_fitted(self, "means_")
        except NotFittedError:
            raise _NotFitted("FigueiredoJainGMM: call fit(X) before sampling") from None
        rng = make_rng(random_state)
        comp = rng.choice(self.n_components_, size=n_samples, p=self.weights_)
        out = np.empty((n_samples, self.n_features_in_))
        for m in range(self.n_components_):
            sel = comp == m
            out[sel] = rng.multivariate_normal(self.means_[m], self.covariances_[m], size=int(sel.sum()))
        return out

"""Figueiredo-Jain estimator: model selection, recovery, annihilation, API."""

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.usermodel import FigueiredoJainGMM


def _mixture(rng, means, weights, sigma, n):
    counts = rng.multinomial(n, weights)
    X = np.concatenate([rng.normal(m, sigma, size=(c, len(m))) for m, c in zip(means, counts, strict=True)])
    return X[rng.permutation(len(X))]


MEANS = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.0, 0.3, 0.15]])
WEIGHTS = np.array([0.5, 0.3, 0.2])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_selects_k_and_recovers_means_and_weights(seed):
    rng = np.random.default_rng(seed)
    X = _mixture(rng, MEANS, WEIGHTS, 0.03, 2000)
    g = FigueiredoJainGMM(k_max=10, random_state=seed).fit(X)
    assert g.n_components_ == 3
    order = [int(np.argmin(np.linalg.norm(g.means_ - m, axis=1))) for m in MEANS]
    assert sorted(order) == [0, 1, 2]
    np.testing.assert_allclose(g.means_[order], MEANS, atol=0.01)
    np.testing.assert_allclose(g.weights_[order], WEIGHTS, atol=0.04)
    np.testing.assert_allclose(g.covariances_[order[0]], 0.03**2 * np.eye(3), atol=3e-4)
    assert g.weights_.sum() == pytest.approx(1.0)


def test_two_dimensional_four_components():
    rng = np.random.default_rng(5)
    means = np.array([[0, 0], [4, 0], [0, 4], [4, 4]], float)
    X = _mixture(rng, means, [0.25] * 4, 0.5, 1200)
    g = FigueiredoJainGMM(k_max=12, random_state=3).fit(X)
    assert g.n_components_ == 4


def test_single_gaussian_selects_one():
    X = np.random.default_rng(3).normal(size=(800, 3))
    g = FigueiredoJainGMM(k_max=8, random_state=0).fit(X)
    assert g.n_components_ == 1
    np.testing.assert_allclose(g.covariances_[0], np.eye(3), atol=0.15)


def test_annihilation_removes_unsupported_components_during_em():
    # few samples: a 3-D full Gaussian needs N/2 = 4.5 effective samples; 25 components cannot all survive
    rng = np.random.default_rng(0)
    X = _mixture(rng, MEANS, WEIGHTS, 0.03, 60)
    g = FigueiredoJainGMM(k_max=25, random_state=0).fit(X)
    first_k = g.mml_path_[0][0]
    assert first_k < 25  # annihilated inside the first CEM^2 run, before any forced removal
    # each surviving component must be supported by more than N/2 = 4.5 samples: at most 60 / 4.5 = 13
    assert first_k <= 13


def test_mml_path_decreases_k_to_k_min_and_best_is_minimum():
    X = _mixture(np.random.default_rng(1), MEANS, WEIGHTS, 0.03, 1000)
    g = FigueiredoJainGMM(k_min=2, k_max=6, random_state=0).fit(X)
    ks = [k for k, _ in g.mml_path_]
    assert ks == sorted(ks, reverse=True) and ks[-1] == 2
    assert g.mml_ == pytest.approx(min(c for _, c in g.mml_path_))


def test_k_min_forces_more_components():
    X = np.random.default_rng(3).normal(size=(500, 2))
    g = FigueiredoJainGMM(k_min=3, k_max=5, random_state=0).fit(X)
    assert g.n_components_ >= 3


def test_deterministic_by_seed_and_fit_returns_self():
    X = _mixture(np.random.default_rng(2), MEANS, WEIGHTS, 0.03, 500)
    a = FigueiredoJainGMM(random_state=7)
    assert a.fit(X) is a
    b = FigueiredoJainGMM(random_state=7).fit(X)
    np.testing.assert_array_equal(a.means_, b.means_)


def test_predict_and_score_samples_agree_with_scipy():
    from scipy.stats import multivariate_normal

    X = _mixture(np.random.default_rng(4), MEANS, WEIGHTS, 0.03, 900)
    g = FigueiredoJainGMM(random_state=0).fit(X)
    ref = np.log(sum(w * multivariate_normal(m, c).pdf(X[:20])
                     for w, m, c in zip(g.weights_, g.means_, g.covariances_, strict=True)))
    # log densities are sums of terms of size ~10 (log weight, log det, Mahalanobis) rounded at that
    # magnitude, so the error is absolute (~1e-14), not relative: a log density near 0 would fail an
    # rtol-only bound. scipy factorises the covariance differently (eigh): allow 1e-9 either way.
    np.testing.assert_allclose(g.score_samples(X[:20]), ref, rtol=1e-9, atol=1e-9)
    labels = g.predict(X)
    assert labels.shape == (900,) and set(labels.tolist()) <= set(range(g.n_components_))
    assert np.allclose(g.predict_proba(X[:5]).sum(axis=1), 1.0)


def test_comparable_to_sklearn_bic_on_separated_data():
    from sklearn.mixture import GaussianMixture

    X = _mixture(np.random.default_rng(8), MEANS, WEIGHTS, 0.03, 1500)
    bic = [GaussianMixture(k, random_state=0).fit(X).bic(X) for k in range(1, 7)]
    assert FigueiredoJainGMM(random_state=0).fit(X).n_components_ == int(np.argmin(bic)) + 1


@pytest.mark.parametrize("bad", [np.zeros(10), [[1.0, np.nan], [0.0, 1.0]], [[1.0]]])
def test_bad_input_rejected(bad):
    with pytest.raises(InputError):
        FigueiredoJainGMM().fit(bad)


def test_bad_parameters_rejected_in_fit():
    X = np.random.default_rng(0).normal(size=(50, 2))
    with pytest.raises(InputError, match="k_max"):
        FigueiredoJainGMM(k_min=3, k_max=2).fit(X)
    with pytest.raises(InputError, match="fit"):
        FigueiredoJainGMM().predict(X)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.SkipTestWarning")
def test_passes_scikit_learn_check_estimator():
    """Every scikit-learn estimator check applies and passes (the array-API one skips unless
    SCIPY_ARRAY_API is set): input validation messages, n_features_in_, pickling, cloning, idempotent
    fit, sample-order and subset invariance of score_samples/predict/predict_proba, dtype handling."""
    from sklearn.utils.estimator_checks import check_estimator

    results = check_estimator(FigueiredoJainGMM(random_state=0), on_fail=None)
    failed = {r["check_name"]: repr(r["exception"]) for r in results if r["status"] == "failed"}
    assert not failed
    assert len(results) > 30


def test_base_estimator_params_clone_and_errors():
    from sklearn.base import clone
    from sklearn.exceptions import NotFittedError

    g = FigueiredoJainGMM(k_max=4, random_state=3)
    assert g.get_params()["k_max"] == 4 and set(g.get_params()) == {
        "k_min", "k_max", "tol", "max_iter", "reg_covar", "init_scale", "random_state"}
    assert g.set_params(k_min=2) is g and g.k_min == 2
    with pytest.raises(ValueError, match="Invalid parameter"):
        g.set_params(n_components=3)
    X = _mixture(np.random.default_rng(6), MEANS, WEIGHTS, 0.03, 400)
    a, b = g.fit(X), clone(g).fit(X)
    np.testing.assert_array_equal(a.means_, b.means_)
    with pytest.raises(NotFittedError):  # also an InputError (test_bad_parameters_rejected_in_fit)
        FigueiredoJainGMM().score_samples(X)
    with pytest.raises(InputError, match="X: X has 2 features, but FigueiredoJainGMM is expecting 3"):
        a.predict(X[:, :2])
    with pytest.raises(TypeError):  # scikit-learn's convention for non-numeric data; also an InputError
        FigueiredoJainGMM().fit(np.array([[{"a": 1}, 1.0]] * 30, dtype=object))


def test_profile_store_import_does_not_load_scikit_learn():
    import subprocess
    import sys

    code = "import sys, dressbot.usermodel.store, dressbot.usermodel; print(int('sklearn' in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0"]  # the shoe's profile store stays light; FigueiredoJainGMM loads it on first use


def _reference_fit(X, k_max, seed, k_min=1, tol=1e-4, max_iter=1000, reg_covar=1e-9, init_scale=0.1):
    """CEM^2 on the MML criterion written plainly (one posterior matrix recomputed in full after every
    component update, samples in rows): the reference the estimator's vectorised path must reproduce."""
    from dressbot.core.rng import make_rng

    rng = make_rng(seed)
    n, d = X.shape
    npar = d + d * (d + 1) / 2
    k = min(k_max, n)
    means = X[rng.choice(n, size=k, replace=False)].copy()
    var0 = max(float(np.trace(np.atleast_2d(np.cov(X.T)))) / d, 1e-12)
    covs = np.repeat((init_scale * var0 * np.eye(d))[None], k, axis=0)
    w = np.full(k, 1.0 / k)
    alive = np.ones(k, dtype=bool)

    def logpdf(mu, c):
        L = np.linalg.cholesky(c)
        z = np.linalg.solve(L, (X - mu).T)
        return -0.5 * (d * np.log(2 * np.pi) + 2 * np.sum(np.log(np.diag(L))) + np.sum(z * z, axis=0))

    logdens = np.stack([logpdf(means[m], covs[m]) for m in range(k)], axis=1)

    def estep():
        with np.errstate(divide="ignore"):
            lu = np.where(alive, logdens + np.log(w), -np.inf)
        mx = lu.max(axis=1, keepdims=True)
        lse = np.log(np.exp(lu - mx).sum(axis=1, keepdims=True)) + mx
        return float(lse.sum()), np.exp(lu - lse)

    def mml(ll):
        return (npar / 2 * np.sum(np.log(n * w[alive] / 12)) + alive.sum() / 2 * np.log(n / 12)
                + alive.sum() * (npar + 1) / 2 - ll)

    best, path, sweeps = None, [], 0
    while True:
        ll, post = estep()
        cost = mml(ll)
        for _ in range(max_iter):
            sweeps += 1
            for m in np.flatnonzero(alive):
                w[m] = max(0.0, post[:, m].sum() - npar / 2) / n
                if w[m] <= 0:
                    alive[m] = False
                else:
                    sw = post[:, m].sum()
                    means[m] = post[:, m] @ X / sw
                    D = X - means[m]
                    covs[m] = (D * post[:, m][:, None]).T @ D / sw + reg_covar * np.eye(d)
                    logdens[:, m] = logpdf(means[m], covs[m])
                w[~alive] = 0
                w /= w.sum()
                ll, post = estep()
            new = mml(ll)
            done = abs(new - cost) < tol * abs(cost)
            cost = new
            if done:
                break
        path.append((int(alive.sum()), cost))
        if best is None or cost < best[0]:
            best = (cost, w[alive].copy(), means[alive].copy(), covs[alive].copy())
        if alive.sum() <= k_min:
            break
        live = np.flatnonzero(alive)
        alive[live[np.argmin(w[live])]] = False
        w[~alive] = 0
        w /= w.sum()
    return best, path, sweeps


@pytest.mark.parametrize("case", range(8))
def test_fit_reproduces_the_plain_reference_to_floating_point_tolerance(case):
    rng = np.random.default_rng(20 + case)
    d, K = (1, 2, 3)[case % 3], 1 + case % 4
    X = np.concatenate([rng.normal(m, rng.uniform(0.05, 0.3), (int(rng.integers(100, 700)), d))
                        for m in rng.uniform(-1, 1, (K, d))])
    k_max = (6, 10, 15)[case % 3]
    (cost, w, mu, cov), path, sweeps = _reference_fit(X, k_max, case)
    g = FigueiredoJainGMM(k_max=k_max, random_state=case).fit(X)
    assert g.n_iter_ == sweeps and [k for k, _ in g.mml_path_] == [k for k, _ in path]
    np.testing.assert_allclose(g.weights_, w, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.means_, mu, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.covariances_, cov, rtol=1e-8, atol=1e-14)
    assert g.mml_ == pytest.approx(cost, rel=1e-10)

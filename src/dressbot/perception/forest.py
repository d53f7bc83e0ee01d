"""Randomised decision forest over depth comparison features (seed 003, §III-A; Shotton et al. 2013).

Training follows Shotton et al. for each tree: every split node draws ``n_features`` random offset
pairs theta = (u, v) and ``n_thresholds`` thresholds tau per feature, sends sample pixel n left when
``f_theta(I, n) < tau`` and keeps the (theta, tau) with the largest information gain (Shannon entropy of
the body-part labels); leaves store the label distribution of their training pixels.

The implementation is vectorised numpy and grows a tree breadth first: all nodes of one level are
evaluated together, in chunks of pixels grouped by node, so the Python overhead does not grow with the
number of nodes.  Candidate thresholds are the feature values of random training pixels of the node.
An optional cap ``max_node_samples`` evaluates the candidates of large nodes on a random subset of
their pixels (all pixels are still routed); ``None`` uses all of them.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.checks import check_choice
from dressbot.core.errors import InputError
from dressbot.core.rng import make_rng
from dressbot.perception.depth_features import DepthStack, depth_features

log = logging.getLogger(__name__)

F32 = NDArray[np.float32]
F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

__all__ = ["ForestConfig", "PixelSamples", "RandomisedForest", "Tree"]


@dataclass(frozen=True)
class ForestConfig:
    """Training parameters (defaults: seed 003 §IV-A; offsets and leaf size: Shotton et al.).

    Attributes:
        n_trees: trees in the forest (Table II of seed 003 evaluates single trees).
        max_depth: maximum tree depth (10 or 20 in Table II).
        n_features: candidate offset pairs per node (500).
        n_thresholds: candidate thresholds per feature (10).
        max_offset_px_m: offsets u, v uniform in +- this [pixel m] (Shotton et al.: up to ~130).
        min_samples_leaf: smallest number of training pixels a child may get.
        max_node_samples: evaluate split candidates on at most this many pixels of a node (None: all).
    """

    n_trees: int = 1
    max_depth: int = 20
    n_features: int = 500
    n_thresholds: int = 10
    max_offset_px_m: float = 130.0
    min_samples_leaf: int = 5
    max_node_samples: int | None = None

    def validate(self) -> None:
        for name in ("n_trees", "max_depth", "n_features", "n_thresholds", "min_samples_leaf"):
            if int(getattr(self, name)) < 1:
                raise InputError(f"ForestConfig.{name}: expected an integer >= 1, got {getattr(self, name)!r}")
        if self.max_offset_px_m <= 0:
            raise InputError(f"ForestConfig.max_offset_px_m: expected > 0, got {self.max_offset_px_m!r}")


@dataclass
class PixelSamples:
    """Labelled training pixels.

    Attributes:
        img, row, col: (n,) image index into the stack and integer pixel.
        depth_m: (n,) depth of each pixel [m] (> 0).
        label: (n,) class in [0, n_classes).
    """

    img: I64
    row: I64
    col: I64
    depth_m: F32
    label: I64

    def __len__(self) -> int:
        return int(self.label.shape[0])

    def subset(self, idx: I64) -> PixelSamples:
        return PixelSamples(self.img[idx], self.row[idx], self.col[idx], self.depth_m[idx], self.label[idx])


@dataclass
class Tree:
    """One trained tree as flat arrays (node 0 is the root).

    Attributes:
        theta: (N, 4) offsets of split nodes [pixel m].
        tau: (N,) thresholds [m].
        left, right: (N,) child indices (-1 at leaves).
        dist: (N, C) label distribution at each node (used at leaves).
    """

    theta: F32
    tau: F32
    left: I64
    right: I64
    dist: F32

    @property
    def n_nodes(self) -> int:
        return int(self.tau.shape[0])

    @property
    def depth(self) -> int:
        d = np.zeros(self.n_nodes, dtype=np.int64)
        for i in range(self.n_nodes):
            if self.left[i] >= 0:
                d[self.left[i]] = d[self.right[i]] = d[i] + 1
        return int(d.max())

    def leaf_of(self, stack: DepthStack, s: PixelSamples, backend: str = "numba") -> I64:
        """Leaf index reached by each pixel."""
        kern = _numba_kernels() if backend == "numba" else None
        if kern is not None:
            loc = stack.locate(s.img, s.row, s.col)
            inv = (np.float32(1.0) / s.depth_m).astype(np.float32)
            out: I64 = kern["leaves"](stack.arrays()[0], loc.off, loc.row, loc.col, loc.rmax, loc.cmax,
                                      loc.stride, inv, self.theta, self.tau, self.left, self.right)
            return out
        node = np.zeros(len(s), dtype=np.int64)
        active = np.flatnonzero(self.left[node] >= 0)
        while active.size:
            nd = node[active]
            f = depth_features(stack, s.img[active], s.row[active], s.col[active], s.depth_m[active],
                               self.theta[nd][:, None, :])[:, 0]
            node[active] = np.where(f < self.tau[nd], self.left[nd], self.right[nd])
            active = active[self.left[node[active]] >= 0]
        return node


def _entropy(counts: F64) -> F64:
    """Shannon entropy [bit] along the last axis of class counts."""
    tot = counts.sum(axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(tot > 0, counts / tot, 0.0)
        h = -np.sum(np.where(p > 0, p * np.log2(p), 0.0), axis=-1)
    out: F64 = h
    return out


# -- counter-based random draws: theta and threshold picks of node i at a level are a pure function of
#    (level seed, node id), so the numba and numpy paths (and any grouping of nodes) draw the same values
_GOLD = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_PICK_SALT = np.uint64(0xD1B54A32D192ED03)


def _splitmix(x: NDArray[np.uint64]) -> NDArray[np.uint64]:
    with np.errstate(over="ignore"):
        z = x + _GOLD
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
    out: NDArray[np.uint64] = z ^ (z >> np.uint64(31))
    return out


def _hash_uniform(seed: np.uint64, node: I64, n: int) -> F64:
    """(m, n) uniforms in [0, 1) for nodes (m,)."""
    with np.errstate(over="ignore"):
        x = (seed + (node.astype(np.uint64)[:, None] << np.uint64(21))
             + np.arange(n, dtype=np.uint64)[None, :])
    out: F64 = (_splitmix(x) >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
    return out


def _node_thetas(seed: np.uint64, node: I64, F: int, max_off: float) -> F32:
    u = _hash_uniform(seed, node, 4 * F).reshape(-1, F, 4)
    out: F32 = ((2.0 * u - 1.0) * max_off).astype(np.float32)
    return out


def _node_picks(seed: np.uint64, node: I64, T: int, counts: I64) -> I64:
    u = _hash_uniform(seed ^ _PICK_SALT, node, T)
    out: I64 = np.minimum((u * counts[:, None]).astype(np.int64), counts[:, None] - 1)
    return out


def _best_splits_numpy(stack: DepthStack, s: PixelSamples, pix: I64, starts: I64, counts: I64, node: I64,
                       seed: np.uint64, parent_counts: F64, cfg: ForestConfig,
                       C: int) -> tuple[I64, F32, F64, F32]:
    """Reference implementation: best (feature, threshold) of each node; pixels ``pix`` grouped by node."""
    F, T = cfg.n_features, cfg.n_thresholds
    m = node.shape[0]
    best_gain = np.full(m, -np.inf)
    best_tau = np.zeros(m, dtype=np.float32)
    best_theta = np.zeros((m, 4), dtype=np.float32)
    parent_h = _entropy(parent_counts)
    picks = starts[:, None] + _node_picks(seed, node, T, counts)
    for j in range(m):
        a, b = int(starts[j]), int(starts[j] + counts[j])
        if b <= a:
            continue
        th = _node_thetas(seed, node[j : j + 1], F, cfg.max_offset_px_m)[0]
        sub = pix[a:b]
        fv = depth_features(stack, s.img[sub], s.row[sub], s.col[sub], s.depth_m[sub], th)  # (n, F)
        thr = np.sort(fv[picks[j] - a].T, axis=1)  # (F, T)
        bins = np.zeros(fv.shape, dtype=np.int64)
        for t in range(T):
            bins += fv >= thr[None, :, t]
        key = (np.arange(F)[None, :] * (T + 1) + bins) * C + s.label[sub][:, None]
        hist = np.bincount(key.ravel(), minlength=F * (T + 1) * C).reshape(F, T + 1, C).astype(np.float64)
        left = np.cumsum(hist, axis=1)[:, :T, :]
        right = hist.sum(axis=1, keepdims=True) - left
        nl, nr = left.sum(-1), right.sum(-1)
        gain = parent_h[j] - (nl * _entropy(left) + nr * _entropy(right)) / (nl + nr)
        gain = np.where((nl >= cfg.min_samples_leaf) & (nr >= cfg.min_samples_leaf), gain, -np.inf).ravel()
        k = int(np.argmax(gain))
        best_gain[j] = gain[k]
        best_tau[j] = thr[k // T, k % T]
        best_theta[j] = th[k // T]
    return np.zeros(m, np.int64), best_tau, best_gain, best_theta


try:  # the fast path (extra "fast"); without numba the forest runs on the numpy reference path
    import numba as _numba
except ImportError:  # pragma: no cover - depends on the installation (missing, or built for another numpy)
    _numba = None  # type: ignore[assignment]


def _njit(fn: Callable[..., Any]) -> Any:
    return _numba.njit(cache=True, nogil=True)(fn) if _numba is not None else fn


_u64 = np.uint64


@_njit
def _k_splitmix(x: np.uint64) -> np.uint64:
    z = x + _u64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> _u64(30))) * _u64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> _u64(27))) * _u64(0x94D049BB133111EB)
    return z ^ (z >> _u64(31))

@_njit
def _k_hash_u(seed: np.uint64, node: np.int64, i: np.int64) -> float:
    x = seed + (_u64(node) << _u64(21)) + _u64(i)
    return float(_k_splitmix(x) >> _u64(11)) * (1.0 / 9007199254740992.0)

@_njit
def _k_probe(flat, off, r, c, rmax, cmax, stride, dr, dc):
    rr = min(max(r + dr, 0), rmax)
    cc = min(max(c + dc, 0), cmax)
    return flat[off + rr * stride + cc]

@_njit
def _k_feature(flat, off, r, c, rmax, cmax, stride, inv, t0, t1, t2, t3):
    # seed 003, eq. (1)
    a = _k_probe(flat, off, r, c, rmax, cmax, stride, np.int32(np.floor(t0 * inv + np.float32(0.5))),
              np.int32(np.floor(t1 * inv + np.float32(0.5))))
    b = _k_probe(flat, off, r, c, rmax, cmax, stride, np.int32(np.floor(t2 * inv + np.float32(0.5))),
              np.int32(np.floor(t3 * inv + np.float32(0.5))))
    return a - b

@_njit
def _k_entropy(cnt, n):
    h = 0.0
    if n <= 0:
        return 0.0
    for k in range(cnt.shape[0]):
        if cnt[k] > 0:
            p = cnt[k] / n
            h -= p * np.log2(p)
    return h

@_njit
def _k_best_splits(flat, off, row, col, rmax, cmax, stride, inv, label, starts, counts, node, seed,
                F, T, C, max_off, min_leaf, parent_counts):
    m = node.shape[0]
    best_gain = np.full(m, -np.inf)
    best_tau = np.zeros(m, dtype=np.float32)
    best_theta = np.zeros((m, 4), dtype=np.float32)
    theta = np.zeros((F, 4), dtype=np.float32)
    thr = np.zeros((F, T), dtype=np.float32)
    hist = np.zeros((F, T + 1, C), dtype=np.int64)
    left = np.zeros(C, dtype=np.float64)
    right = np.zeros(C, dtype=np.float64)
    pick_seed = seed ^ _u64(0xD1B54A32D192ED03)
    for j in range(m):
        a = starts[j]
        n = counts[j]
        if n <= 0:
            continue
        for f in range(F):
            for k in range(4):
                theta[f, k] = np.float32((2.0 * _k_hash_u(seed, node[j], 4 * f + k) - 1.0) * max_off)
        for t in range(T):
            pi = a + min(np.int64(_k_hash_u(pick_seed, node[j], t) * n), n - 1)
            for f in range(F):
                thr[f, t] = _k_feature(flat, off[pi], row[pi], col[pi], rmax[pi], cmax[pi], stride[pi], inv[pi],
                                    theta[f, 0], theta[f, 1], theta[f, 2], theta[f, 3])
        for f in range(F):
            thr[f].sort()
        hist[:] = 0
        for i in range(a, a + n):
            lb = label[i]
            for f in range(F):
                v = _k_feature(flat, off[i], row[i], col[i], rmax[i], cmax[i], stride[i], inv[i],
                            theta[f, 0], theta[f, 1], theta[f, 2], theta[f, 3])
                b = 0
                while b < T and v >= thr[f, b]:
                    b += 1
                hist[f, b, lb] += 1
        ph = _k_entropy(parent_counts[j], parent_counts[j].sum())
        for f in range(F):
            left[:] = 0.0
            for k in range(C):
                right[k] = 0.0
                for b in range(T + 1):
                    right[k] += hist[f, b, k]
            for t in range(T):
                for k in range(C):
                    left[k] += hist[f, t, k]
                    right[k] -= hist[f, t, k]
                nl = left.sum()
                nr = right.sum()
                if nl < min_leaf or nr < min_leaf:
                    continue
                g = ph - (nl * _k_entropy(left, nl) + nr * _k_entropy(right, nr)) / (nl + nr)
                if g > best_gain[j]:
                    best_gain[j] = g
                    best_tau[j] = thr[f, t]
                    best_theta[j] = theta[f]
    return best_tau, best_gain, best_theta

@_njit
def _k_leaves(flat, off, row, col, rmax, cmax, stride, inv, theta, tau, left, right):
    n = row.shape[0]
    out = np.zeros(n, dtype=np.int64)
    for i in range(n):
        nd = 0
        while left[nd] >= 0:
            v = _k_feature(flat, off[i], row[i], col[i], rmax[i], cmax[i], stride[i], inv[i],
                        theta[nd, 0], theta[nd, 1], theta[nd, 2], theta[nd, 3])
            nd = left[nd] if v < tau[nd] else right[nd]
        out[i] = nd
    return out



def _numba_kernels() -> dict[str, Any] | None:
    """The compiled kernels, or None if numba is not installed."""
    if _numba is None:
        log.warning("numba is not installed: the forest runs on the slower numpy path "
                    "(pip install 'dressbot[fast]')")
        return None
    return {"best_splits": _k_best_splits, "leaves": _k_leaves}


def _best_splits(stack: DepthStack, s: PixelSamples, pix: I64, starts: I64, counts: I64, node: I64,
                 seed: np.uint64, parent_counts: F64, cfg: ForestConfig, C: int,
                 backend: str) -> tuple[F32, F64, F32]:
    kern = _numba_kernels() if backend == "numba" else None
    if kern is None:
        _, tau, gain, theta = _best_splits_numpy(stack, s, pix, starts, counts, node, seed, parent_counts, cfg, C)
        return tau, gain, theta
    flat = stack.arrays()[0]
    loc = stack.locate(s.img[pix], s.row[pix], s.col[pix])
    inv = (np.float32(1.0) / s.depth_m[pix]).astype(np.float32)
    tau, gain, theta = kern["best_splits"](
        flat, loc.off, loc.row, loc.col, loc.rmax, loc.cmax, loc.stride, inv, s.label[pix],
        starts.astype(np.int64), counts.astype(np.int64), node.astype(np.int64), np.uint64(seed),
        cfg.n_features, cfg.n_thresholds, C, float(cfg.max_offset_px_m), float(cfg.min_samples_leaf),
        parent_counts.astype(np.float64))
    return tau, gain, theta


def _train_tree(stack: DepthStack, s: PixelSamples, n_classes: int, cfg: ForestConfig,
                rng: np.random.Generator, backend: str = "numba",
                progress: Callable[[int], None] | None = None) -> Tree:
    C = n_classes
    theta_l: list[F32] = [np.zeros(4, np.float32)]
    tau_l: list[float] = [0.0]
    left_l: list[int] = [-1]
    right_l: list[int] = [-1]
    dist_l: list[F32] = [np.bincount(s.label, minlength=C).astype(np.float32)]
    node_of = np.zeros(len(s), dtype=np.int64)  # current node of every training pixel
    frontier = [0]
    for depth in range(cfg.max_depth):
        split_nodes = np.array([nd for nd in frontier if dist_l[nd].sum() >= 2 * cfg.min_samples_leaf
                                and np.count_nonzero(dist_l[nd]) > 1], dtype=np.int64)
        if split_nodes.size == 0:
            break
        seed = np.uint64(rng.integers(0, 2**63, dtype=np.int64))
        local = np.full(len(theta_l), -1, dtype=np.int64)
        local[split_nodes] = np.arange(split_nodes.size)
        m = split_nodes.size
        all_pix = np.flatnonzero(local[node_of] >= 0)
        all_pix = all_pix[np.argsort(local[node_of[all_pix]], kind="stable")]
        pix = all_pix
        counts = np.bincount(local[node_of[pix]], minlength=m)
        if cfg.max_node_samples is not None and np.any(counts > cfg.max_node_samples):
            keep = np.ones(pix.size, dtype=bool)
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
            for j in np.flatnonzero(counts > cfg.max_node_samples):
                drop = rng.permutation(counts[j])[cfg.max_node_samples:]
                keep[starts[j] + drop] = False
            pix = pix[keep]
            counts = np.bincount(local[node_of[pix]], minlength=m)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        parent_counts = np.stack([dist_l[nd] for nd in split_nodes]).astype(np.float64)
        best_tau, best_gain, best_theta = _best_splits(stack, s, pix, starts, counts, split_nodes, seed,
                                                       parent_counts, cfg, C, backend)
        good = np.isfinite(best_gain) & (best_gain > 1e-9)
        new_frontier: list[int] = []
        child_of = np.full(m, -1, dtype=np.int64)
        for j in np.flatnonzero(good):
            nd = int(split_nodes[j])
            theta_l[nd] = best_theta[j]
            tau_l[nd] = float(best_tau[j])
            left_l[nd], right_l[nd] = len(theta_l), len(theta_l) + 1
            child_of[j] = len(theta_l)
            for _ in range(2):
                theta_l.append(np.zeros(4, np.float32))
                tau_l.append(0.0)
                left_l.append(-1)
                right_l.append(-1)
                dist_l.append(np.zeros(C, np.float32))
            new_frontier += [left_l[nd], right_l[nd]]
        # route every pixel of the split nodes (not only an evaluated subset) to its child
        jn = local[node_of[all_pix]]
        sel = good[jn]
        mv, jm = all_pix[sel], jn[sel]
        if mv.size:
            f = depth_features(stack, s.img[mv], s.row[mv], s.col[mv], s.depth_m[mv],
                               best_theta[jm][:, None, :])[:, 0]
            node_of[mv] = np.where(f < best_tau[jm], child_of[jm], child_of[jm] + 1)
            cnt = np.bincount(node_of[mv] * C + s.label[mv], minlength=len(theta_l) * C).reshape(-1, C)
            for nd in new_frontier:
                dist_l[nd] = cnt[nd].astype(np.float32)
        frontier = new_frontier
        log.debug("depth %d: %d nodes split", depth, int(good.sum()))
        if progress is not None:
            progress(depth + 1)
    dist = np.stack(dist_l)
    dist = dist / np.maximum(dist.sum(axis=1, keepdims=True), 1.0)
    return Tree(np.stack(theta_l).astype(np.float32), np.array(tau_l, np.float32),
                np.array(left_l, np.int64), np.array(right_l, np.int64), dist.astype(np.float32))


class RandomisedForest:
    """Per-pixel body-part classifier (scikit-learn style: ``fit`` returns self, fitted ``trees_``).

    Args:
        config: training parameters.
        random_state: seed or generator for features, thresholds and subsampling.
    """

    def __init__(self, config: ForestConfig | None = None,
                 random_state: int | np.random.Generator | None = None, backend: str = "numba") -> None:
        self.config = config or ForestConfig()
        self.random_state = random_state
        self.backend = backend

    def fit(self, stack: DepthStack, samples: PixelSamples, n_classes: int,
            progress: Callable[[int], None] | None = None) -> RandomisedForest:
        """Train ``n_trees`` trees on the labelled pixels (each tree on all of them, as Table II).

        Args:
            stack: depth images the samples index.
            samples: labelled pixels.
            n_classes: number of labels C.
            progress: called with the finished depth level (for a progress bar).
        """
        self.config.validate()
        if len(samples) == 0:
            raise InputError("samples: no training pixels")
        if samples.label.min() < 0 or samples.label.max() >= n_classes:
            raise InputError(f"samples.label: expected classes in [0, {n_classes}), "
                             f"got [{samples.label.min()}, {samples.label.max()}]")
        rng = make_rng(self.random_state)
        self.n_classes_ = int(n_classes)
        check_choice(self.backend, "backend", ("numba", "numpy"))
        self.trees_ = [_train_tree(stack, samples, n_classes, self.config, rng, self.backend, progress)
                       for _ in range(self.config.n_trees)]
        return self

    def predict_proba(self, stack: DepthStack, samples: PixelSamples) -> F32:
        """(n, C) label distribution averaged over the trees."""
        if not hasattr(self, "trees_"):
            raise InputError("RandomisedForest: call fit() before predicting")
        acc = np.zeros((len(samples), self.n_classes_), dtype=np.float32)
        for t in self.trees_:
            acc += t.dist[t.leaf_of(stack, samples, self.backend)]
        out: F32 = (acc / np.float32(len(self.trees_))).astype(np.float32)
        return out

    def predict(self, stack: DepthStack, samples: PixelSamples) -> I64:
        """(n,) most probable label of each pixel."""
        if getattr(self, "trees_", None) is not None and len(self.trees_) == 1:
            # one tree: the average is its leaf distribution, so its most probable label per leaf serves
            t = self.trees_[0]
            return np.argmax(t.dist, axis=1).astype(np.int64)[t.leaf_of(stack, samples, self.backend)]
        return np.argmax(self.predict_proba(stack, samples), axis=1).astype(np.int64)

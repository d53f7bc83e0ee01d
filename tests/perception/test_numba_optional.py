"""numba is an optional extra ("fast"): the package imports and the forest gives the same trees without it."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np

from dressbot.perception.forest import ForestConfig, RandomisedForest

# makes ``import numba`` fail as on an installation without the extra
_BLOCK_NUMBA = "import sys; sys.modules['numba'] = None\n"


def _run_without_numba(code: str) -> str:
    proc = subprocess.run([sys.executable, "-c", _BLOCK_NUMBA + textwrap.dedent(code)],
                          capture_output=True, text=True, check=True, env=None)
    return proc.stdout


def test_every_module_imports_without_numba():
    out = _run_without_numba("""
        import importlib, json, pkgutil
        import dressbot
        bad = {}
        for m in pkgutil.walk_packages(dressbot.__path__, "dressbot."):
            try:
                importlib.import_module(m.name)
            except Exception as exc:
                bad[m.name] = repr(exc)
        print(json.dumps(bad))
    """)
    assert json.loads(out.splitlines()[-1]) == {}


_TOY = """
    import numpy as np
    from dressbot.perception.depth_features import DepthStack
    from dressbot.perception.forest import PixelSamples

    def toy():
        rng = np.random.default_rng(0)
        st = DepthStack()
        cols = [[], [], [], [], []]
        for i in range(4):
            img = np.zeros((40, 50), np.float32)
            r0, c0 = rng.integers(3, 15), rng.integers(3, 15)
            img[r0:r0 + 15, c0:c0 + 10] = 1.0
            img[r0:r0 + 15, c0 + 10:c0 + 20] = 1.3
            st.append(img)
            rr, cc = np.nonzero(img > 0)
            for k, v in enumerate((np.full(rr.size, i), rr, cc, img[rr, cc], (img[rr, cc] > 1.1).astype(np.int64))):
                cols[k].append(v)
        I, R, C, D, Y = (np.concatenate(c) for c in cols)
        return st, PixelSamples(I, R, C, D.astype(np.float32), Y)
"""


def _toy():
    scope: dict = {}
    exec(textwrap.dedent(_TOY), scope)  # the same data in this process and in the subprocess
    return scope["toy"]()


CFG = ForestConfig(max_depth=5, n_features=20, n_thresholds=4, max_offset_px_m=15.0)


def test_forest_without_numba_falls_back_to_the_numpy_path_with_the_same_trees():
    out = _run_without_numba(textwrap.dedent(_TOY) + textwrap.dedent("""
        import json
        from dressbot.perception import forest
        from dressbot.perception.forest import ForestConfig, RandomisedForest
        assert forest._numba is None
        st, s = toy()
        cfg = ForestConfig(max_depth=5, n_features=20, n_thresholds=4, max_offset_px_m=15.0)
        f = RandomisedForest(cfg, random_state=2).fit(st, s, 2)  # default backend "numba"
        t = f.trees_[0]
        print(json.dumps({"tau": t.tau.tolist(), "left": t.left.tolist(), "pred": f.predict(st, s).tolist()}))
    """))
    got = json.loads(out.splitlines()[-1])
    st, s = _toy()
    ref = RandomisedForest(CFG, random_state=2, backend="numpy").fit(st, s, 2)
    np.testing.assert_array_equal(got["tau"], ref.trees_[0].tau)
    np.testing.assert_array_equal(got["left"], ref.trees_[0].left)
    np.testing.assert_array_equal(got["pred"], ref.predict(st, s))
    assert len(got["tau"]) > 3  # a grown tree, not a single leaf

"""Compile the numba kernels of ``dressbot reproduce`` once, at setup (``python -m dressbot.tasks.warm``).

numba compiles a kernel on its first call and keeps the machine code next to the sources
(``cache=True``: ``__pycache__/*.nbi|nbc``, or ``$NUMBA_CACHE_DIR``); later processes load it. On a fresh
clone the first ``reproduce`` compiled the jacket's forest kernels (``perception/forest.py``) and its
top-view ray caster (``sim/raycast.py``) inside its Table II: ~12 s of CPU measured (empty cache
vs. warm cache, same process, ``time.process_time``), which is installation work, not an experiment.
``scripts/setup.sh`` runs this module after installing the package. It runs the ``tiny`` Table II (the
production code path, so the kernels compile for the argument types the quick and full profiles use;
checked: a fresh quick run compiled exactly the signatures the warm-up does, numba's cache indices
compared), keeps nothing but the compiled code, and changes no result (a kernel's machine code does
not depend on when it was compiled).

Without numba (the optional ``fast`` extra) there is nothing to compile and this returns at once.
"""

from __future__ import annotations

import importlib.util
import sys
import time


def warm() -> float:
    """Compile (or load) the kernels; returns the CPU time it took [s]."""
    if importlib.util.find_spec("numba") is None:
        return 0.0
    from dressbot.tasks.jacket.table2 import PROFILES, run_table2

    t0 = time.process_time()
    run_table2(PROFILES["tiny"], progress=False, cache_dir=None)
    return time.process_time() - t0


def main() -> int:
    cpu_s = warm()
    print(f"setup: numba kernels compiled/loaded in {cpu_s:.1f} s CPU", file=sys.stderr)  # noqa: T201
    return 0


if __name__ == "__main__":
    sys.exit(main())

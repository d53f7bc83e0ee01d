"""Optional just-in-time compilation of numeric kernels with numba.

``njit`` compiles a function with ``numba.njit(cache=True, nogil=True)`` when numba is installed and
returns it unchanged otherwise, so every kernel also runs as plain Python (slowly): the same code is
its own reference, and ``NUMBA_DISABLE_JIT=1`` runs it uncompiled for debugging.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

try:
    import numba as _numba
except ModuleNotFoundError:  # pragma: no cover - depends on the installation
    _numba = None  # type: ignore[assignment]

HAVE_NUMBA = _numba is not None


def njit(fn: Callable[..., Any]) -> Any:
    """``fn`` compiled in nopython mode (cached on disk), or ``fn`` itself without numba."""
    return _numba.njit(cache=True, nogil=True)(fn) if _numba is not None else fn


__all__ = ["HAVE_NUMBA", "njit"]

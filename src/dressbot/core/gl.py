"""Choose MuJoCo's offscreen OpenGL backend before MuJoCo is imported (ctypes only, no heavy imports).

MuJoCo reads ``MUJOCO_GL`` when it is first imported; ``import dressbot`` calls :func:`configure_gl` so
every command and test gets EGL, else OSMesa, unless the user chose a backend.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os


def configure_gl() -> str | None:
    """Set ``MUJOCO_GL`` to ``egl`` or ``osmesa`` if unset and the library exists; return the choice."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for backend, sonames, lib in (("egl", ("libEGL.so.1",), "EGL"),
                                  ("osmesa", ("libOSMesa.so.8", "libOSMesa.so.6"), "OSMesa")):
        if _loadable(sonames) or ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            return backend
    return None


def _loadable(sonames: tuple[str, ...]) -> bool:
    """True if one of the shared libraries can be opened (a cheap dlopen, no subprocess)."""
    for name in sonames:
        try:
            ctypes.CDLL(name)
            return True
        except OSError:
            continue
    return False

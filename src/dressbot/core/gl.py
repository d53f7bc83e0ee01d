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
        return chosen.lower()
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


#: values of MUJOCO_GL that MuJoCo's Python bindings accept on Linux
VALID_BACKENDS = ("egl", "osmesa", "glfw", "disable", "disabled", "off", "false", "0")


def check_gl() -> None:
    """Raise :class:`~dressbot.core.errors.RenderError` if ``MUJOCO_GL`` holds a value MuJoCo rejects."""
    from dressbot.core.errors import RenderError

    value = os.environ.get("MUJOCO_GL")
    if value is not None and value.lower() not in VALID_BACKENDS:
        raise RenderError(f"MUJOCO_GL={value!r} is not a rendering backend MuJoCo knows",
                          hint="use MUJOCO_GL=egl (or osmesa), or unset it and dressbot chooses")

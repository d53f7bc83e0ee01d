"""Choice of the offscreen OpenGL backend for MuJoCo rendering: EGL, then OSMesa.

MuJoCo reads ``MUJOCO_GL`` when its rendering module is first imported, so :func:`configure_gl` must
run before ``mujoco.Renderer`` is used; :mod:`dressbot.sim` calls it on import. A backend chosen by the
user (``MUJOCO_GL`` already set) is respected.
"""

from __future__ import annotations

import ctypes.util
import os

from dressbot.core.errors import RenderError


def configure_gl() -> str | None:
    """Set ``MUJOCO_GL`` to ``egl`` or ``osmesa`` if unset and the library exists; return the choice."""
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        return chosen
    for backend, lib in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            return backend
    return None


def make_renderer(model: object, height: int, width: int) -> object:
    """A ``mujoco.Renderer`` of the given size, or a clear :class:`RenderError` when no GL backend works."""
    import mujoco

    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # the GL stack raises many kinds of errors
        raise RenderError(
            f"offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {exc}",
            hint="install Mesa's EGL or OSMesa (scripts/setup.sh does: libegl1, libosmesa6) "
            "or set MUJOCO_GL=egl|osmesa",
        ) from None

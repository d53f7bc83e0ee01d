"""Choice of the offscreen OpenGL backend for MuJoCo rendering: EGL, then OSMesa.

MuJoCo reads ``MUJOCO_GL`` when its rendering module is first imported, so :func:`configure_gl` must
run before ``mujoco.Renderer`` is used; :mod:`dressbot.sim` calls it on import. A backend chosen by the
user (``MUJOCO_GL`` already set) is respected.
"""

from __future__ import annotations

import os

from dressbot.core.errors import RenderError
from dressbot.core.gl import configure_gl

__all__ = ["configure_gl", "make_renderer"]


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

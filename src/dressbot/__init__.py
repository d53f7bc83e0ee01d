"""dressbot: robot-assisted dressing toolkit and MuJoCo testbed.

The package is layered (imports only point downwards)::

    cli -> experiments -> tasks -> hri, usermodel, perception, planning, control, garments
        -> humans, robots -> sim -> core

Importing :mod:`dressbot` is light: MuJoCo, renderers, speech models and viewers load only when the
sub-package that needs them is imported.
"""

__version__ = "0.1.0"


def _configure_gl_early() -> None:
    # MuJoCo reads MUJOCO_GL when it is first imported: choose EGL/OSMesa before anything imports it.
    from dressbot.core.gl import configure_gl

    configure_gl()


_configure_gl_early()

__all__ = ["__version__"]

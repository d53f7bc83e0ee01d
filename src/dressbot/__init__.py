"""dressbot: robot-assisted dressing toolkit and MuJoCo testbed.

The package is layered (imports only point downwards)::

    cli -> experiments -> tasks -> hri, usermodel, perception, planning, control, garments
        -> humans, robots -> sim -> core

Importing :mod:`dressbot` is light: MuJoCo, renderers, speech models and viewers load only when the
sub-package that needs them is imported.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]

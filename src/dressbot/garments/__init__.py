"""Garment component models and their reduced-order mechanics (the default garment simulator).

:mod:`dressbot.garments.tube` holds the shared physics of one compliant tube opening sliding along one
body capsule (fit, friction, capstan amplification, sticking and stretching); each garment (glove,
T-shirt, jacket) builds its topology on top of it. See ``docs/garments.md``.
"""

from dressbot.garments.tube import (
    BodyCapsule,
    SlideResult,
    TubeParams,
    capstan_factor,
    fit_normal_force,
    project_on_capsule,
    ring_clears_capsule,
    ring_enters_tip,
    slide_opening,
)

__all__ = [
    "BodyCapsule",
    "SlideResult",
    "TubeParams",
    "capstan_factor",
    "fit_normal_force",
    "project_on_capsule",
    "ring_clears_capsule",
    "ring_enters_tip",
    "slide_opening",
]

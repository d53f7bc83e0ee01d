"""Frames and transforms, typed configuration, errors, seeded randomness and input checks."""

from dressbot.core.errors import (
    ConfigError,
    DressbotError,
    InputError,
    PerceptionError,
    PlanningError,
    RenderError,
    SafetyStop,
    UnreachableError,
)

__all__ = [
    "ConfigError",
    "DressbotError",
    "InputError",
    "PerceptionError",
    "PlanningError",
    "RenderError",
    "SafetyStop",
    "UnreachableError",
]

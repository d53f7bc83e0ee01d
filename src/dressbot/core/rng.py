"""Seeded randomness: every trial, experiment and generator takes a seed; nothing uses a global RNG."""

from __future__ import annotations

import numpy as np


def make_rng(seed: int | np.random.Generator | None) -> np.random.Generator:
    """Return a ``numpy`` Generator for ``seed`` (an int, an existing Generator, or None for fresh entropy)."""
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


def child_seeds(seed: int, n: int) -> list[int]:
    """Derive ``n`` independent, reproducible integer seeds from one master seed (SeedSequence.spawn)."""
    ss = np.random.SeedSequence(seed)
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in ss.spawn(n)]


def substream(seed: int, name: str) -> np.random.Generator:
    """A generator for one named source of randomness inside a trial (e.g. ``"force_noise"``).

    Separate streams keep e.g. perception noise unchanged when a controller draws more numbers.
    """
    key = [ord(c) for c in name]
    return np.random.default_rng(np.random.SeedSequence([seed, *key]))

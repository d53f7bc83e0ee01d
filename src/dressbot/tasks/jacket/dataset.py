"""Labelled top-view RGB-D data sets of seed 003 (§IV-A): training recordings and test Motions A-D.

:func:`generate_frames` poses the user (:mod:`dressbot.tasks.jacket.motions`) and renders every frame
with :class:`~dressbot.tasks.jacket.topview.TopViewRenderer`, deterministically from a seed.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.humans import BODY_SIZES
from dressbot.tasks.jacket.motions import MOTIONS, motion_poses, random_poses
from dressbot.tasks.jacket.topview import (
    BODY_SIZE_NAMES,
    Frame,
    TopViewCameraConfig,
    TopViewRenderer,
    UserPlacement,
    body_geometry,
    topview_user,
)

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class DatasetConfig:
    """What one data set holds.

    Attributes:
        n_frames: number of frames.
        motion: "random" (training) or one of "A"-"D".
        right_limitation: right-arm limitation level in [0, 1] (§IV-A: the user pretends a limited right arm).
        body_sizes: body sizes drawn uniformly per frame (``dressbot.humans`` presets, ``BODY_SIZE_NAMES``).
        seed: master seed.
        camera: the top-view camera.
        placement: where the user sits.
    """

    n_frames: int = 100
    motion: str = "random"
    right_limitation: float = 0.0
    body_sizes: tuple[str, ...] = BODY_SIZE_NAMES
    seed: int = 0
    camera: TopViewCameraConfig = field(default_factory=TopViewCameraConfig)
    placement: UserPlacement = field(default_factory=UserPlacement)


class FrameMeta(NamedTuple):
    """Ground truth of one generated frame: joint vector (n_joints,) [rad] of the ``UpperBody``, body size
    name, part centres (8, 3) [m] (``UpperBody.part_centres``, robot frame)."""

    q: F64
    body_size: str
    part_centres_m: F64


def generate_frames(cfg: DatasetConfig, noise: bool = True) -> Iterator[tuple[Frame, FrameMeta]]:
    """Yield ``(Frame, FrameMeta)`` for each frame of the data set, deterministically from ``cfg.seed``.

    A frame sequence of one motion uses one body size (one person per recording); random training frames
    draw a body size per frame.
    """
    if cfg.motion != "random" and cfg.motion not in MOTIONS:
        raise InputError(f"motion: {cfg.motion!r} is not 'random' or one of {', '.join(MOTIONS)}")
    for b in cfg.body_sizes:
        if b not in BODY_SIZES:
            raise InputError(f"body_sizes: {b!r} is not one of {', '.join(BODY_SIZES)}")
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 3]))
    noise_rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 4]))
    bodies = {name: topview_user(name, cfg.right_limitation, cfg.placement) for name in cfg.body_sizes}
    if cfg.motion == "random":
        sizes = [cfg.body_sizes[i] for i in rng.integers(0, len(cfg.body_sizes), cfg.n_frames)]
        q_all: list[F64] = [np.zeros(0)] * cfg.n_frames
        for name in cfg.body_sizes:  # poses per size, in a fixed order
            idx = [i for i, s in enumerate(sizes) if s == name]
            if idx:
                for i, q in zip(idx, random_poses(bodies[name], len(idx), rng, cfg.camera), strict=True):
                    q_all[i] = q
    else:
        sizes = [cfg.body_sizes[int(rng.integers(0, len(cfg.body_sizes)))]] * cfg.n_frames
        q_all = list(motion_poses(cfg.motion, cfg.n_frames, bodies[sizes[0]], rng))
    renderer = TopViewRenderer(cfg.camera, floor_z_m=cfg.placement.floor_z_m)
    for i in range(cfg.n_frames):
        body = bodies[sizes[i]]
        q = q_all[i][None]
        frame = renderer.render(body_geometry(body, q), 0, noise_rng, noise=noise)
        yield frame, FrameMeta(q_all[i].copy(), sizes[i], body.part_centres(q)[0])

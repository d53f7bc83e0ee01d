"""Depth comparison features (seed 003, eq. (1); Shotton et al. 2013).

    f_theta(I, n) = d_I(n + u / d_I(n)) - d_I(n + v / d_I(n)),   theta = (u, v)

Offsets ``u``, ``v`` are in [pixel m]: dividing by the depth of pixel ``n`` [m] turns them into pixel
offsets that shrink as the person moves away, so the feature responds to the same body point at any
distance (depth invariance).  A probe outside the image or on the background reads
:data:`BACKGROUND_DEPTH_M`.

Images are held in a :class:`DepthStack`: each filtered depth image is cropped to the bounding box of
its foreground (everything outside that box is background anyway), so thousands of 640x480 training
frames fit in memory.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import InputError

F32 = NDArray[np.float32]
I64 = NDArray[np.int64]
I32 = NDArray[np.int32]

#: depth read by probes outside the image or on the background [m] ("a large positive constant")
BACKGROUND_DEPTH_M = 10.0

__all__ = ["BACKGROUND_DEPTH_M", "DepthStack", "depth_features", "sample_offsets"]


class DepthStack:
    """Filtered depth images (0 = background) cropped to their foreground boxes.

    Args:
        depths: sequence of (H, W) depth images [m]; 0 marks background/filtered pixels.
    """

    def __init__(self, depths: Sequence[ArrayLike] = ()) -> None:
        self._chunks: list[F32] = []
        self._meta: list[tuple[int, int, int, int]] = []  # r0, c0, h, w
        self.shape: tuple[int, int] | None = None
        for d in depths:
            self.append(d)
        self._flat: F32 | None = None

    def __len__(self) -> int:
        return len(self._meta)

    def append(self, depth: ArrayLike) -> int:
        """Add one image; returns its index."""
        D = np.asarray(depth, dtype=np.float32)
        if D.ndim != 2:
            raise InputError(f"depth: expected an (H, W) image, got shape {D.shape}")
        if self.shape is None:
            self.shape = (int(D.shape[0]), int(D.shape[1]))
        elif D.shape != self.shape:
            raise InputError(f"depth: expected shape {self.shape} like the other images, got {D.shape}")
        fg = D > 0
        if not np.any(fg):
            r0 = c0 = 0
            inner = np.zeros((0, 0), dtype=np.float32)
        else:
            rows, cols = np.flatnonzero(fg.any(axis=1)), np.flatnonzero(fg.any(axis=0))
            r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
            inner = np.where(fg[r0:r1, c0:c1], D[r0:r1, c0:c1], np.float32(BACKGROUND_DEPTH_M))
        # a one-pixel background border: probes are clamped into the padded crop, so any probe outside
        # the foreground box reads the border, i.e. the background constant
        crop = np.full((inner.shape[0] + 2, inner.shape[1] + 2), BACKGROUND_DEPTH_M, dtype=np.float32)
        crop[1:-1, 1:-1] = inner
        self._chunks.append(crop.ravel())
        self._meta.append((r0 - 1, c0 - 1, crop.shape[0], crop.shape[1]))
        self._flat = None
        return len(self._meta) - 1

    def _arrays(self) -> tuple[F32, I32, I32, I32, I32, I32]:
        if self._flat is None:
            self._flat = np.concatenate(self._chunks) if self._chunks else np.zeros(0, np.float32)
            m = np.array(self._meta, dtype=np.int64).reshape(-1, 4)
            sizes = m[:, 2] * m[:, 3]
            if sizes.sum() >= 2**31:
                raise InputError("DepthStack: more than 2^31 stored pixels; use fewer images")
            self._off = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32)
            self._r0, self._c0 = m[:, 0].astype(np.int32), m[:, 1].astype(np.int32)
            self._h, self._w = m[:, 2].astype(np.int32), m[:, 3].astype(np.int32)
        return self._flat, self._off, self._r0, self._c0, self._h, self._w

    def arrays(self) -> tuple[F32, I32, I32, I32, I32, I32]:
        """(flat pixels, per-image offset, row origin, column origin, padded height, padded width)."""
        return self._arrays()

    @property
    def nbytes(self) -> int:
        return int(sum(c.nbytes for c in self._chunks))

    def locate(self, img: ArrayLike, row: ArrayLike, col: ArrayLike) -> PixelLocation:
        """Per-pixel addressing data for repeated probing around the pixels ``(img, row, col)``."""
        _, off, r0, c0, h, w = self._arrays()
        im = np.asarray(img, dtype=np.int64)
        return PixelLocation(off[im], (np.asarray(row) - r0[im]).astype(np.int32),
                             (np.asarray(col) - c0[im]).astype(np.int32), h[im] - 1, w[im] - 1, w[im])

    def read_at(self, loc: PixelLocation, drow: I32, dcol: I32) -> F32:
        """Depth at ``(row + drow, col + dcol)`` of each located pixel; ``drow``/``dcol`` broadcast (n, ...)."""
        flat = self._arrays()[0]
        ex = (slice(None),) + (None,) * (np.ndim(drow) - 1)
        r = np.minimum(np.maximum(loc.row[ex] + drow, 0), loc.rmax[ex])
        c = np.minimum(np.maximum(loc.col[ex] + dcol, 0), loc.cmax[ex])
        out: F32 = flat[loc.off[ex] + r * loc.stride[ex] + c]
        return out

    def read(self, img: ArrayLike, row: ArrayLike, col: ArrayLike) -> F32:
        """Depth at integer pixels of images ``img`` (background/outside: ``BACKGROUND_DEPTH_M``) [m]."""
        im = np.asarray(img, dtype=np.int64)
        R, C = np.broadcast_arrays(np.asarray(row), np.asarray(col))
        im = np.broadcast_to(im, R.shape)
        loc = self.locate(im.ravel(), R.ravel(), C.ravel())
        zero = np.zeros(R.size, np.int32)
        return self.read_at(loc, zero, zero).reshape(R.shape)


class PixelLocation(NamedTuple):
    """Addressing of pixels inside a :class:`DepthStack` (all (n,) int32)."""

    off: I32
    row: I32
    col: I32
    rmax: I32
    cmax: I32
    stride: I32


def sample_offsets(n: int, max_offset_px_m: float, rng: np.random.Generator) -> F32:
    """``n`` random feature parameters theta = (u_row, u_col, v_row, v_col), uniform in +-max [pixel m]."""
    return rng.uniform(-max_offset_px_m, max_offset_px_m, size=(n, 4)).astype(np.float32)


def depth_features(
    stack: DepthStack, img: ArrayLike, row: ArrayLike, col: ArrayLike, depth_m: ArrayLike, theta: ArrayLike,
    loc: PixelLocation | None = None,
) -> F32:
    """Eq. (1) for pixels x features.

    Args:
        stack: the depth images.
        img, row, col: (n,) image index and integer pixel of each sample.
        depth_m: (n,) d_I(n) of each sample [m] (> 0).
        theta: (F, 4) offsets (u_row, u_col, v_row, v_col) [pixel m], or (n, F, 4) per-sample offsets.
        loc: ``stack.locate(img, row, col)`` if already computed.

    Returns:
        (n, F) feature values [m].
    """
    th = np.asarray(theta, dtype=np.float32)
    if th.ndim == 2:
        th = th[None]
    if th.shape[-1] != 4:
        raise InputError(f"theta: expected (..., 4) offsets, got shape {th.shape}")
    if loc is None:
        loc = stack.locate(img, row, col)
    inv = (np.float32(1.0) / np.asarray(depth_m, dtype=np.float32))[:, None]
    # seed 003, eq. (1): probes at n + u / d(n) and n + v / d(n)
    du_r = np.floor(th[..., 0] * inv + np.float32(0.5)).astype(np.int32)
    du_c = np.floor(th[..., 1] * inv + np.float32(0.5)).astype(np.int32)
    dv_r = np.floor(th[..., 2] * inv + np.float32(0.5)).astype(np.int32)
    dv_c = np.floor(th[..., 3] * inv + np.float32(0.5)).astype(np.int32)
    out: F32 = stack.read_at(loc, du_r, du_c) - stack.read_at(loc, dv_r, dv_c)
    return out


def check_depth_image(depth: ArrayLike, name: str = "depth") -> NDArray[np.float64]:
    """A finite (H, W) depth image [m] with no negative values (0 = no return)."""
    D = check_array(depth, name, shape=(None, None))
    if np.any(D < 0):
        raise InputError(f"{name}: negative depths; expected metres >= 0 (0 = no return)")
    return D

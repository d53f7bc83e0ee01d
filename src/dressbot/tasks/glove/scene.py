"""The glove scene: hand, torso RGB-D camera (RealSense L515-like) and the painted glove's proxies.

The camera sits on Baxter's torso looking down at the hand (pose below, world frame [m]); 55 deg
vertical field of view, 480 x 360 px. The glove is drawn in the world as one visual-only capsule proxy
per component in its paint colour (``dressbot.sim.proxies``), the palm as a painted seam along the
back of the glove; :func:`proxy_capsules` gives their geometry from the glove's state (the simulated
appearance, evaluated by the world's camera just before an image is taken).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dressbot.core.transforms import make_transform
from dressbot.garments.glove import FINGER_NAMES, GloveModel
from dressbot.perception.glove_features import PAINT_RGB, PinholeView
from dressbot.sim.camera import intrinsics_from_fovy

F64 = NDArray[np.float64]

CAMERA_POS_M = (0.40, 0.0, 1.35)
CAMERA_TARGET_M = (0.68, 0.0, 0.95)
FOVY_DEG = 55.0
#: the glove palm is painted as a seam along its back: radius, height above the hand axis, and the gap
#: it leaves before the finger line (so the finger openings stay visible) [m]
SEAM_RADIUS_M = 0.008
SEAM_HEIGHT_M = 0.016
SEAM_GAP_M = 0.02
#: the painted glove fingers are drawn this much thicker than their rest radius [m]
FINGER_PAINT_MARGIN_M = 0.0015
#: the proxies' names: the palm's seam and the five glove fingers
PROXIES: tuple[str, ...] = ("wrist", *FINGER_NAMES)


def camera_view(width: int = 480, height: int = 360) -> PinholeView:
    """The torso camera (optical frame: z forward, x right, y down)."""
    pos = np.asarray(CAMERA_POS_M, dtype=float)
    z = np.asarray(CAMERA_TARGET_M, dtype=float) - pos
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    y = -(up - (up @ z) * z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R = np.column_stack([x, y, z])
    return PinholeView(intrinsics_from_fovy(FOVY_DEG, width, height), make_transform(R, pos), width, height)


def proxy_rgba() -> dict[str, tuple[float, float, float, float]]:
    """Paint colour (RGBA in [0, 1]) of each proxy."""
    return {n: (PAINT_RGB[n][0] / 255, PAINT_RGB[n][1] / 255, PAINT_RGB[n][2] / 255, 1.0) for n in PROXIES}


def proxy_capsules(model: GloveModel) -> dict[str, tuple[F64, F64, float]]:
    """The painted proxies (end points (3,) [m], radius [m]) of the glove's current state."""
    sk = model.skeleton()
    dorsal = model.hand.R[:, 1]
    out: dict[str, tuple[F64, F64, float]] = {}
    for k, name in enumerate(PROXIES):
        c1, c2 = sk[f"c_{k + 1}_1"], sk[f"c_{k + 1}_2"]
        if name == "wrist":  # the seam on the back of the glove palm, ending before the finger line
            u = (c2 - c1) / max(float(np.linalg.norm(c2 - c1)), 1e-9)
            out[name] = (c1 + SEAM_HEIGHT_M * dorsal, c2 - SEAM_GAP_M * u + SEAM_HEIGHT_M * dorsal, SEAM_RADIUS_M)
        else:
            out[name] = (c1, c2, model.finger_tubes[k - 1].rest_radius_m + FINGER_PAINT_MARGIN_M)
    return out

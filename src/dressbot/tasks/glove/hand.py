"""The mannequin hand of the glove scene (seed 000 §IV-A): open palm, fingers spread, fixed joints.

Until :mod:`dressbot.humans` provides the shared mannequin hand, this module builds the hand's
components from stated adult anthropometry (right hand, palm down, fingers towards the robot).
Dimensions [m]: palm length (wrist to middle MCP) 0.098, knuckle spacing 0.020, finger lengths
(MCP to tip) index 0.075, middle 0.083, ring 0.078, little 0.062, thumb (CMC to tip) 0.080; radii from
the finger circumferences (0.053-0.069 m) of an adult mannequin hand.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.garments.glove import GloveHand
from dressbot.garments.tube import BodyCapsule

F64 = NDArray[np.float64]

#: (name, base (x, z) in the hand frame [m], length [m], spread angle towards +x [deg], radius [m])
FINGER_LAYOUT: tuple[tuple[str, tuple[float, float], float, float, float], ...] = (
    ("thumb", (0.030, 0.035), 0.080, 40.0, 0.0110),
    ("index", (0.029, 0.095), 0.075, 8.0, 0.0095),
    ("middle", (0.009, 0.098), 0.083, 1.0, 0.0100),
    ("ring", (-0.011, 0.095), 0.078, -7.0, 0.0095),
    ("little", (-0.031, 0.088), 0.062, -15.0, 0.0085),
)
#: girth-equivalent radius of the palm + closed fingers, for the wrist opening [m]
ROOT_RADIUS_M = 0.033

#: default placement: wrist centre in the world [m]; fingers point to -x (towards the robot), back up
WRIST_WORLD_M = (0.80, 0.0, 0.95)


def hand_frame_world() -> F64:
    """(3, 3) columns x (lateral), y (back of the hand), z (wrist -> fingertips) in the world."""
    z = np.array([-1.0, 0.0, 0.0])
    y = np.array([0.0, 0.0, 1.0])
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def make_hand(wrist_world_m: ArrayLike = WRIST_WORLD_M, R_world_hand: ArrayLike | None = None) -> GloveHand:
    """The glove scene's hand placed with its wrist at ``wrist_world_m`` (3,) [m]."""
    o = np.asarray(wrist_world_m, dtype=float)
    R = hand_frame_world() if R_world_hand is None else np.asarray(R_world_hand, dtype=float)

    def world(x: float, z: float) -> tuple[float, float, float]:
        p = o + R @ np.array([x, 0.0, z])
        return (float(p[0]), float(p[1]), float(p[2]))

    fingers = []
    tips_z = []
    for name, (bx, bz), length, spread_deg, radius in FINGER_LAYOUT:
        a = math.radians(spread_deg)
        tx, tz = bx + length * math.sin(a), bz + length * math.cos(a)
        tips_z.append(tz)
        fingers.append(BodyCapsule(name, world(bx, bz), world(tx, tz), radius))
    root = BodyCapsule("hand", world(0.0, 0.0), world(0.0, max(tips_z)), ROOT_RADIUS_M)
    R_t = tuple(tuple(float(v) for v in row) for row in R)
    hand = GloveHand(root=root, fingers=tuple(fingers), R_world_hand=R_t)
    hand.validate()
    return hand

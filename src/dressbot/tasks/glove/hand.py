"""The mannequin hand of the glove scene (seed 000 §IV-A): open palm, fingers spread, fixed joints.

Built from the shared :class:`dressbot.humans.Hand` (right hand, back of the hand up, fingers pointing
at the robot): finger capsules MCP -> tip (thumb MCP -> tip) and the root body component from the wrist
along the hand axis to the farthest fingertip, with the palm's girth-equivalent radius.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.garments.glove import FINGER_NAMES, GloveHand
from dressbot.garments.tube import BodyCapsule

F64 = NDArray[np.float64]

#: default placement: wrist centre in the world [m]; fingers point to -x (towards the robot), back up
WRIST_WORLD_M = (0.80, 0.0, 0.95)


def hand_frame_world() -> F64:
    """(3, 3) columns x (lateral, thumb side), y (back of the hand), z (wrist -> fingertips) in the world."""
    z = np.array([-1.0, 0.0, 0.0])
    y = np.array([0.0, 0.0, 1.0])
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def shared_hand(wrist_world_m: ArrayLike = WRIST_WORLD_M, R_world_hand: ArrayLike | None = None) -> Any:
    """The shared mannequin hand (``dressbot.humans.Hand``) in the glove scene's pose."""
    from dressbot.humans import Hand, HandParams

    R = hand_frame_world() if R_world_hand is None else np.asarray(R_world_hand, dtype=float)
    return Hand(HandParams.from_pose(np.asarray(wrist_world_m, dtype=float), R, side="right"))


def make_hand(wrist_world_m: ArrayLike = WRIST_WORLD_M, R_world_hand: ArrayLike | None = None) -> GloveHand:
    """The glove task's view of the hand: root capsule and five finger capsules."""
    h = shared_hand(wrist_world_m, R_world_hand)
    caps = h.finger_capsules()
    fingers = tuple(caps[n] for n in FINGER_NAMES)
    R = np.asarray(h.R_world_hand, dtype=float)
    wrist = np.asarray(h.p_world_wrist, dtype=float)
    reach = max(float((f.tip_array - wrist) @ R[:, 2]) for f in fingers)
    tip = wrist + reach * R[:, 2]
    root = BodyCapsule("hand", tuple(float(v) for v in wrist), tuple(float(v) for v in tip),  # type: ignore[arg-type]
                       float(h.palm_radius_m))
    rows = tuple((float(r[0]), float(r[1]), float(r[2])) for r in R)
    hand = GloveHand(root=root, fingers=fingers, R_world_hand=rows)
    hand.validate()
    return hand


def pip_root_depth_m(hand: GloveHand) -> float:
    """Mean root-axis depth of the index..little PIP joints (landmarks of the shared hand) [m]."""
    h = shared_hand(hand.root.base_array, hand.R)
    lm = h.landmarks
    return float(np.mean([hand.root_coordinate(np.asarray(lm[f"{n}_pip"])) for n in FINGER_NAMES[1:]]))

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


#: the hand's section counts the geometry that rises above this height on the hand's dorsal axis y [m]:
#: the grippers come down from above to the grasp height (the root axis), so parts lying lower (the
#: thumb, palmar side, tops 13 mm below the axis) pass under their jaws; 5 mm below the axis (our choice)
SECTION_FLOOR_M = -0.005
#: spacing of the section's rows along the root axis [m]
SECTION_STEP_M = 0.005


def _section(h: Any, root_length_m: float) -> tuple[tuple[float, float, float], ...]:
    """The rows of ``GloveHand.section_m`` from the shared hand's geoms (every link, as in its MJCF).

    At each root depth ``s`` (plane ``z = L - s`` of the hand frame), the lateral reach of the boxes,
    spheres and capsules that cut the plane above :data:`SECTION_FLOOR_M`; capsules are sampled as
    spheres along their segment (every 1 mm).
    """
    R = np.asarray(h.R_world_hand, dtype=float)
    w = np.asarray(h.p_world_wrist, dtype=float)
    Rl, pl = h.tree.link_poses()
    spheres: list[tuple[F64, float]] = []  # centres in the hand frame, radius
    boxes: list[tuple[F64, F64]] = []
    for i, link in enumerate(h.tree.links):
        for g in link.geoms:
            a = R.T @ (pl[0, i] + Rl[0, i] @ np.asarray(g.from_, dtype=float) - w)
            if g.kind == "box":
                boxes.append((a, np.asarray(g.size, dtype=float)))  # axis-aligned with the hand frame
            elif g.kind == "sphere" or g.to is None:
                spheres.append((a, float(g.size[0])))
            else:
                b = R.T @ (pl[0, i] + Rl[0, i] @ np.asarray(g.to, dtype=float) - w)
                n = max(2, int(np.linalg.norm(b - a) / 0.001) + 1)
                spheres.extend((a + t * (b - a), float(g.size[0])) for t in np.linspace(0.0, 1.0, n))
    sph = np.array([[*c, r] for c, r in spheres])
    depths = np.arange(0.0, root_length_m + 0.12 + 1e-9, SECTION_STEP_M)
    dz = np.abs(sph[None, :, 2] - (root_length_m - depths)[:, None])  # (depths, spheres)
    rho2 = np.maximum(sph[None, :, 3] ** 2 - dz**2, 0.0)
    dy = np.maximum(0.0, SECTION_FLOOR_M - sph[None, :, 1])
    half = np.sqrt(np.maximum(rho2 - dy**2, 0.0))
    cut = (dz < sph[None, :, 3]) & (dy**2 < rho2)
    lo = np.max(np.where(cut, half - sph[None, :, 0], 0.0), axis=1, initial=0.0)
    hi = np.max(np.where(cut, sph[None, :, 0] + half, 0.0), axis=1, initial=0.0)
    for c, hs in boxes:
        inb = (np.abs(c[2] - (root_length_m - depths)) <= hs[2]) & (c[1] + hs[1] >= SECTION_FLOOR_M)
        lo = np.where(inb, np.maximum(lo, hs[0] - c[0]), lo)
        hi = np.where(inb, np.maximum(hi, c[0] + hs[0]), hi)
    rows = [(round(float(d), 6), round(float(a), 6), round(float(b), 6))
            for d, a, b in zip(depths, lo, hi, strict=True)]
    return tuple(rows)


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
    hand = GloveHand(root=root, fingers=fingers, R_world_hand=rows, section_m=_section(h, root.length_m))
    hand.validate()
    return hand


def pip_root_depth_m(hand: GloveHand) -> float:
    """Mean root-axis depth of the index..little PIP joints (landmarks of the shared hand) [m]."""
    h = shared_hand(hand.root.base_array, hand.R)
    lm = h.landmarks
    return float(np.mean([hand.root_coordinate(np.asarray(lm[f"{n}_pip"])) for n in FINGER_NAMES[1:]]))

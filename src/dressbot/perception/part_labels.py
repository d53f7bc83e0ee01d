"""The eight upper-body parts of seed 003 and the clothing colours that label them (§III-A).

The user wears an upper-body garment of eight colours, one per part (L/R shoulder, upper arm, forearm,
hand); the colours give the training labels of the body-part forest (:class:`~dressbot.perception.
body_parts.ColourLabeller`), and the forest predicts the same labels from depth alone. Neck and head
are one more label (``HEAD_LABEL``), removed with the head filter; ``BACKGROUND_LABEL`` is everything else.
"""

from __future__ import annotations

__all__ = ["BACKGROUND_LABEL", "HEAD_COLOUR_RGB", "HEAD_LABEL", "N_PARTS", "PARTS", "PART_COLOURS_RGB"]

#: the eight body parts of seed 003, in label order
PARTS: tuple[str, ...] = (
    "l_shoulder", "r_shoulder", "l_upper_arm", "r_upper_arm", "l_forearm", "r_forearm", "l_hand", "r_hand",
)
N_PARTS = len(PARTS)
HEAD_LABEL = 8
BACKGROUND_LABEL = -1

#: clothing colours (sRGB 0-255) of the eight parts: saturated, well apart in L*a*b*
PART_COLOURS_RGB: tuple[tuple[int, int, int], ...] = (
    (200, 30, 30), (30, 160, 40), (30, 60, 200), (230, 210, 30),
    (190, 40, 190), (30, 190, 200), (240, 130, 20), (110, 40, 150),
)
HEAD_COLOUR_RGB = (120, 85, 60)  # hair / skin

"""Putting the foot into the shoe that hangs on its ribbon (issue 16 item 2): geometry, not a success draw.

**The hanging shoe** (seed 002 §II-C6, Fig. 3(b): a 3 cm x 17 cm ribbon on top of the shoe, grasped by the
four fingers at its middle, where the marker is). Our reading: both ends of the ribbon are fixed to the
opening's rim on either side of the shoe's centre of mass, so the shoe hangs level below the gripper as a
pendulum at rest, its rim ``RIBBON_HANG_M`` (half the ribbon) below the grasp point. The swing after the
arm's last move is not integrated: the foot arrives at least one reaction time (0.6-1.2 s) after the
robot stopped, several periods of a ~9 cm pendulum (0.6 s). The shoe is free to turn about the
vertical on its ribbon (a bifilar suspension with little restoring torque), so the study passes no yaw
error: the participant aims at the opening they see, and a toe inside turns the shoe with the foot.

**The foot** is the participant's foot capsule (``SeatedUser.foot_capsule``: heel->toe segment, radius
``r``). **The shoe** (a clog, "cros-type shoes commonly used by patients", §II-B) is sized for the
participant: the interior is the capsule's bounding box plus allowances (below); its opening is the
rear part of the top, ``OPENING_FRACTION`` of the interior length.

**Insertion** (shoe frame: x heel->toe along the heading, y to the left, z up, origin at the interior's
heel end on the insole centre line): the participant aims the toe at the opening's centre and lowers it
through the opening, then slides the foot forward until the toe meets the toe box, the sole on the insole.
The toe crosses the rim plane at the aimed point plus the placement error ``(e_x, e_y)``.

- *dropped*: the toe misses the opening. For the shoe hanging on its ribbon (the study's case) that is
  the toe's *centre* crossing outside the opening, over a wall or beyond the heel or the vamp: while the
  centre is over the opening, the toe's sphere meeting the rim pushes the rim outward (the contact normal
  points from the rim to the sphere's centre) and the shoe, a pendulum with a lateral stiffness of only
  m g / l (~35 N/m for a 0.3 kg clog on 8.5 cm of ribbon: 0.35 N per cm), swings aside until the opening
  is centred under the foot. For a rigidly held shoe (``hanging=False``) the rim does not give and the
  toe's whole sphere must fit through the opening where it crosses;
- *on*: after sliding in, the whole capsule is inside the interior (both end spheres within the walls,
  plus the foam's ``COMPLIANCE_M``), with the foot's yaw relative to the shoe (0 for a freely
  hanging shoe; a rigidly held one keeps it);
- otherwise *not on* (through the opening but the foot does not fit, e.g. too skew).

This geometric model is the default. ``tasks.shoe.hanging_shoe`` (``--shoe mujoco``, MuJoCo WAM only)
hangs the shoe from the gripper by its ribbon in MuJoCo, where the swing and the foot-shoe contact come
from the simulator; it scores the final poses with :func:`capsule_inside`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError

F64 = NDArray[np.float64]

#: grasp point to the opening's rim [m]: half the 17 cm ribbon (paper's size; our reading of Fig. 3(b))
RIBBON_HANG_M = 0.085
#: interior length beyond the foot capsule [m] (our choice: ~15 mm toe allowance of a shoe's size)
LENGTH_ALLOWANCE_M = 0.015
#: interior width beyond the foot capsule [m] (our choice: a roomy clog)
WIDTH_ALLOWANCE_M = 0.02
#: interior height beyond the foot capsule [m] (our choice)
HEIGHT_ALLOWANCE_M = 0.02
#: how far the foam walls give [m] (our choice)
COMPLIANCE_M = 0.005
#: the opening's length as a fraction of the interior length (our choice: the rear half of a clog)
OPENING_FRACTION = 0.55


class FitOutcome(Enum):
    ON = "on"
    DROPPED = "dropped"
    NOT_ON = "not_on"


@dataclass(frozen=True)
class Shoe:
    """Interior of a shoe [m] (shoe frame, module docstring)."""

    length_m: float
    width_m: float
    height_m: float
    opening_length_m: float

    @classmethod
    def for_foot(cls, foot_length_m: float, foot_radius_m: float) -> Shoe:
        """The participant's size: the capsule (segment ``foot_length_m``, radius) plus the allowances."""
        if foot_length_m <= 0 or foot_radius_m <= 0:
            raise InputError("shoe: foot length and radius must be > 0")
        length = foot_length_m + 2 * foot_radius_m + LENGTH_ALLOWANCE_M
        return cls(length, 2 * foot_radius_m + WIDTH_ALLOWANCE_M, 2 * foot_radius_m + HEIGHT_ALLOWANCE_M,
                   OPENING_FRACTION * length)


def hanging_shoe_rim_world(grasp_point_world_m: F64) -> F64:
    """Centre of the rim of a shoe hanging at rest from the grasp point (world [m], z up)."""
    return np.asarray(grasp_point_world_m, dtype=float) - np.array([0.0, 0.0, RIBBON_HANG_M])


def capsule_inside(heel: F64, toe: F64, radius_m: float, shoe: Shoe, slack_m: float = COMPLIANCE_M) -> bool:
    """Both end spheres of the capsule heel-toe (shoe frame [m]) inside the interior (+ slack)."""
    for p in (np.asarray(heel, dtype=float), np.asarray(toe, dtype=float)):
        if p[0] - radius_m < -slack_m or p[0] + radius_m > shoe.length_m + slack_m:
            return False
        if abs(p[1]) + radius_m > shoe.width_m / 2 + slack_m:
            return False
        if p[2] - radius_m < -slack_m or p[2] + radius_m > shoe.height_m + slack_m:
            return False
    return True


def through_opening(toe_x_m: float, toe_y_m: float, radius_m: float, shoe: Shoe,
                    slack_m: float = COMPLIANCE_M) -> bool:
    """The toe's sphere, crossing the rim plane at (x, y) (shoe frame), fits through the opening."""
    return (radius_m - slack_m <= toe_x_m <= shoe.opening_length_m - radius_m + slack_m
            and abs(toe_y_m) <= shoe.width_m / 2 - radius_m + slack_m)


def centre_over_opening(toe_x_m: float, toe_y_m: float, shoe: Shoe) -> bool:
    """The toe's centre crosses the rim plane at (x, y) (shoe frame) over the opening: the condition for a
    shoe hanging on its ribbon, which the rim's contact pushes aside (module docstring)."""
    return 0.0 <= toe_x_m <= shoe.opening_length_m and abs(toe_y_m) <= shoe.width_m / 2


def insert_foot(shoe: Shoe, foot_length_m: float, foot_radius_m: float, error_xy_m: tuple[float, float],
                yaw_error_rad: float, hanging: bool = True) -> FitOutcome:
    """One insertion (module docstring): aimed at the opening's centre, off by ``error_xy_m`` where the toe
    crosses the rim, the foot turned by ``yaw_error_rad`` relative to the shoe's heading.

    ``hanging`` (the study): the shoe hangs on its ribbon and is pushed aside by the toe while the toe's
    centre is over the opening, ending with the toe as far off the centre line as the interior allows;
    False: a rigidly held shoe, the toe's sphere must fit through the opening where it crosses.
    """
    ex, ey = error_xy_m
    x_cross = shoe.opening_length_m / 2 + ex
    if hanging:
        if not centre_over_opening(x_cross, ey, shoe):
            return FitOutcome.DROPPED
        room = max(0.0, shoe.width_m / 2 - foot_radius_m)
        ey = float(np.clip(ey, -room, room))  # the shoe swung aside until its wall met the toe
    elif not through_opening(x_cross, ey, foot_radius_m, shoe):
        return FitOutcome.DROPPED
    # slide forward until the toe sphere meets the toe box, sole on the insole; the toe keeps its lateral place
    toe = np.array([shoe.length_m - foot_radius_m, ey, foot_radius_m])
    heel = toe - foot_length_m * np.array([math.cos(yaw_error_rad), math.sin(yaw_error_rad), 0.0])
    return FitOutcome.ON if capsule_inside(heel, toe, foot_radius_m, shoe) else FitOutcome.NOT_ON


__all__ = ["FitOutcome", "Shoe", "capsule_inside", "centre_over_opening", "hanging_shoe_rim_world", "insert_foot",
           "through_opening"]

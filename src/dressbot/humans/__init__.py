"""Parametric, posable people for dressbot: exact Python geometry plus MJCF bodies.

Models (see ``docs/humans.md``):

* :class:`Hand` / :class:`HandParams` - mannequin hand with 21 landmarks (seed 000);
* :class:`Mannequin` / :class:`MannequinParams` - seed 001 mannequin, arms towards the robot;
* :class:`UpperBody` / :class:`UpperBodyParams` - articulated upper body with narrowable ranges (seed 003);
* :class:`SeatedUser` / :class:`SeatedUserParams` - seated user with legs, pointing (seed 002);
* :class:`Kinect skeleton <KinectSkeleton>` read-out of any body (seed 002's 25 Kinect v2 joints).

Frames: world z up, metres, radians. Left/right are the subject's own.
"""

from dressbot.humans.anthropometry import BODY_SIZES, BodySize, body_size
from dressbot.humans.arm import ARM_JOINTS, ArmRanges
from dressbot.humans.hand import FINGERS, HAND_LANDMARKS, Hand, HandParams
from dressbot.humans.mannequin import Mannequin, MannequinParams
from dressbot.humans.seated import LEG_JOINTS, LegRanges, PointingHabit, PointingPose, SeatedUser, SeatedUserParams
from dressbot.humans.skeleton import KINECT_JOINTS, KinectSkeleton, TrackingState, skeleton, skeleton_from_points
from dressbot.humans.upper_body import (
    BODY_PARTS,
    PART_COLOURS,
    UpperBody,
    UpperBodyParams,
    right_arm_limitation,
)

__all__ = [
    "LEG_JOINTS",
    "LegRanges",
    "PointingHabit",
    "PointingPose",
    "SeatedUser",
    "SeatedUserParams",
    "ARM_JOINTS",
    "ArmRanges",
    "BODY_PARTS",
    "PART_COLOURS",
    "UpperBody",
    "UpperBodyParams",
    "right_arm_limitation",
    "BODY_SIZES",
    "BodySize",
    "Mannequin",
    "MannequinParams",
    "body_size",
    "skeleton",
    "skeleton_from_points",
    "FINGERS",
    "HAND_LANDMARKS",
    "KINECT_JOINTS",
    "Hand",
    "HandParams",
    "KinectSkeleton",
    "TrackingState",
]

"""Parametric, posable people for dressbot: exact Python geometry plus MJCF bodies.

Models (see ``docs/humans.md``):

* :class:`Hand` / :class:`HandParams` - mannequin hand with 21 landmarks (seed 000);
* :class:`Mannequin` / :class:`MannequinParams` - seed 001 mannequin, arms towards the robot;
* :class:`Kinect skeleton <KinectSkeleton>` read-out of any body (seed 002's 25 Kinect v2 joints).

Frames: world z up, metres, radians. Left/right are the subject's own.
"""

from dressbot.humans.anthropometry import BODY_SIZES, BodySize, body_size
from dressbot.humans.hand import FINGERS, HAND_LANDMARKS, Hand, HandParams
from dressbot.humans.mannequin import Mannequin, MannequinParams
from dressbot.humans.skeleton import KINECT_JOINTS, KinectSkeleton, TrackingState, skeleton_from_points

__all__ = [
    "BODY_SIZES",
    "BodySize",
    "Mannequin",
    "MannequinParams",
    "body_size",
    "skeleton_from_points",
    "FINGERS",
    "HAND_LANDMARKS",
    "KINECT_JOINTS",
    "Hand",
    "HandParams",
    "KinectSkeleton",
    "TrackingState",
]

"""Parametric, posable people for dressbot: exact Python geometry plus MJCF bodies.

Models (see ``docs/humans.md``):

* :class:`Hand` / :class:`HandParams` - mannequin hand with 21 landmarks (seed 000);
* :class:`Kinect skeleton <KinectSkeleton>` read-out of any body (seed 002's 25 Kinect v2 joints).

Frames: world z up, metres, radians. Left/right are the subject's own.
"""

from dressbot.humans.hand import FINGERS, HAND_LANDMARKS, Hand, HandParams
from dressbot.humans.skeleton import KINECT_JOINTS, KinectSkeleton, TrackingState

__all__ = [
    "FINGERS",
    "HAND_LANDMARKS",
    "KINECT_JOINTS",
    "Hand",
    "HandParams",
    "KinectSkeleton",
    "TrackingState",
]

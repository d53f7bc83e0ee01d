"""Controllers of the papers, wrench estimation and filters, IK, and the one safety monitor.

* :class:`ResolvedRateController` — seed 000 eq. (1) with damped least squares;
  :class:`WeightedResolvedRate` — eq. (1) with task-space row weights over explicit state
  (:class:`TipState`, :class:`PoseTarget`; the T-shirt's tracker);
* :class:`HybridForcePosition` — seed 000 eq. (2); :class:`HybridForceVision` — seed 000 eq. (4);
  both mapped to joints by eq. (3);
* :class:`CartesianWaypoints` — linear constant-velocity waypoint paths;
* :class:`WrenchEstimator` — Baxter-style wrench from joint torques, deadband (seed 000) and median
  filter (seed 001);
* :class:`SafetyMonitor` — joint, velocity, force, workspace limits and user stop/abort;
* :mod:`dressbot.control.ik` — mink IK (imported on use).
"""

from dressbot.control.filters import LowPass, MedianFilter, deadband
from dressbot.control.hybrid import HybridForcePosition, HybridForceVision, applied_force_world
from dressbot.control.resolved_rate import (
    ResolvedRateController,
    damped_pinv,
    joint_velocities_for_twist,
    pose_error,
)
from dressbot.control.safety import SafetyConfig, SafetyEvent, SafetyMonitor
from dressbot.control.trajectory import CartesianWaypoints, PathSample, straight_line
from dressbot.control.weighted_resolved_rate import PoseTarget, TipState, WeightedResolvedRate
from dressbot.control.wrench import WrenchEstimator, WrenchEstimatorConfig

__all__ = [
    "CartesianWaypoints",
    "HybridForcePosition",
    "HybridForceVision",
    "LowPass",
    "MedianFilter",
    "PathSample",
    "PoseTarget",
    "ResolvedRateController",
    "SafetyConfig",
    "SafetyEvent",
    "SafetyMonitor",
    "TipState",
    "WeightedResolvedRate",
    "WrenchEstimator",
    "WrenchEstimatorConfig",
    "applied_force_world",
    "damped_pinv",
    "deadband",
    "joint_velocities_for_twist",
    "pose_error",
    "straight_line",
]

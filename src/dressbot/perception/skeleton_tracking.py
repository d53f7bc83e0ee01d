"""Simulated Kinect 2 skeleton tracking (seed 002, §II-C3): 25 joints at 10 Hz, several users, the
closest one selected.

The Kinect for Windows SDK tracks up to six users, each with a persistent ``userID``; seed 002 follows the
user closest to the robot. Here the true joints come from the body model (``dressbot.humans``
``KinectSkeleton``), and the sensor adds what a real tracker does to them:

- a frame rate (10 Hz in the paper): :meth:`SkeletonTracker.due` says when the next frame exists;
- per-joint Gaussian position noise (``joint_noise_m`` per axis);
- per-joint dropouts (the joint is reported ``NOT_TRACKED`` with a NaN position) and whole lost frames;
- a field of view and depth range: joints outside it are not tracked, a user whose SpineBase is outside
  is not reported at all.

Noise values are stated in :class:`TrackingConfig`; they are choices of the order reported for Kinect v2
joint jitter/accuracy (a few centimetres), not fitted to seed 002's results.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.rng import substream
from dressbot.humans.skeleton import KINECT_JOINTS, KinectSkeleton, TrackingState

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class TrackingConfig:
    """Kinect 2 tracking model.

    Attributes:
        rate_hz: skeleton frame rate [Hz] (seed 002: 10).
        joint_noise_m: standard deviation of each joint coordinate [m] (chosen: 0.01).
        joint_dropout: probability that a joint is not tracked in a frame (chosen: 0.02).
        frame_loss: probability that a whole frame is lost (chosen: 0.01).
        hfov_deg, vfov_deg: depth camera field of view [deg] (Kinect v2: 70.6 x 60).
        range_m: working depth range [m] (Kinect v2: 0.5-4.5).
        max_users: users tracked at once (Kinect v2: 6).
    """

    rate_hz: float = 10.0
    joint_noise_m: float = 0.01
    joint_dropout: float = 0.02
    frame_loss: float = 0.01
    hfov_deg: float = 70.6
    vfov_deg: float = 60.0
    range_m: tuple[float, float] = (0.5, 4.5)
    max_users: int = 6


@dataclass(frozen=True)
class TrackedFrame:
    """One skeleton frame of the selected user.

    Attributes:
        time_s: frame time [s].
        user_id: tracking id of the selected (closest) user.
        skeleton: the noisy skeleton (robot frame), NOT_TRACKED joints as NaN.
        user_ids: every user in view, closest first.
    """

    time_s: float
    user_id: int
    skeleton: KinectSkeleton
    user_ids: tuple[int, ...]

    def joint(self, name: str) -> F64 | None:
        """A tracked joint's position (3,) [m], or None."""
        return self.skeleton[name] if self.skeleton.tracked[name] else None


class SkeletonTracker:
    """A Kinect 2 looking at the users.

    Args:
        T_robot_camera: (4, 4) camera optical frame (z forward, x right, y down) in the robot frame.
        config: noise, rate and field of view.
        seed: trial seed; noise comes from ``substream(seed, "skeleton")``.
        p_robot_reference: (3,) point "the robot" whose closest user is selected [m] (robot base).
    """

    def __init__(self, T_robot_camera: ArrayLike, config: TrackingConfig | None = None, seed: int = 0,
                 p_robot_reference: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        self.T_robot_camera = check_array(T_robot_camera, "T_robot_camera", shape=(4, 4))
        self.config = config or TrackingConfig()
        self._rng = substream(seed, "skeleton")
        self._ref = np.asarray(p_robot_reference, dtype=float)
        self._next_time_s = 0.0
        self._tan_h = math.tan(math.radians(self.config.hfov_deg) / 2)
        self._tan_v = math.tan(math.radians(self.config.vfov_deg) / 2)

    def due(self, time_s: float) -> bool:
        """True when a new frame is available at ``time_s`` (frames every 1 / rate_hz)."""
        return time_s + 1e-9 >= self._next_time_s

    def in_view(self, p_robot: ArrayLike) -> NDArray[np.bool_]:
        """(n,) whether points (n, 3) in the robot frame are inside the field of view and range."""
        p = np.atleast_2d(np.asarray(p_robot, dtype=float))
        R, t = self.T_robot_camera[:3, :3], self.T_robot_camera[:3, 3]
        pc = (p - t) @ R  # camera coordinates
        z = pc[:, 2]
        lo, hi = self.config.range_m
        with np.errstate(invalid="ignore", divide="ignore"):
            ok = (z > lo) & (z < hi) & (np.abs(pc[:, 0]) <= self._tan_h * z) & (np.abs(pc[:, 1]) <= self._tan_v * z)
        return np.asarray(ok & np.all(np.isfinite(p), axis=1))

    def observe(self, time_s: float, users: Mapping[int, KinectSkeleton]) -> TrackedFrame | None:
        """The frame at ``time_s`` for the closest user in view, or None (no user, or a lost frame).

        Args:
            time_s: current time [s]; the next frame is due 1 / rate_hz later.
            users: true skeletons (robot frame) by tracking id.
        """
        cfg = self.config
        self._next_time_s = max(self._next_time_s, time_s) + 1.0 / cfg.rate_hz
        if self._rng.random() < cfg.frame_loss:
            return None
        visible: list[tuple[float, int]] = []
        for uid, sk in users.items():
            base = sk["SpineBase"]
            if sk.tracked["SpineBase"] and bool(self.in_view(base)[0]):
                visible.append((float(np.linalg.norm(base - self._ref)), uid))
        if not visible:
            return None
        visible.sort()
        visible = visible[: cfg.max_users]
        uid = visible[0][1]
        sk = users[uid]
        pos: dict[str, F64] = {}
        states: dict[str, TrackingState] = {}
        true = sk.as_array()
        noisy = true + self._rng.normal(0.0, cfg.joint_noise_m, true.shape)
        dropped = self._rng.random(len(KINECT_JOINTS)) < cfg.joint_dropout
        seen = self.in_view(true)
        for i, name in enumerate(KINECT_JOINTS):
            st = sk.states[name]
            if st == TrackingState.NOT_TRACKED or dropped[i] or not seen[i]:
                pos[name] = np.full(3, np.nan)
                states[name] = TrackingState.NOT_TRACKED
            else:
                pos[name] = noisy[i]
                states[name] = st
        return TrackedFrame(time_s, uid, KinectSkeleton(pos, states), tuple(u for _, u in visible))

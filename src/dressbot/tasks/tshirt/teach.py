"""Teaching phase (seed 001, §3.2, Fig. 3): a kinesthetic demonstration of both arms.

The arms are back-drivable (gravity-compensated) and a scripted teacher moves the grippers, which hold
the T-shirt, along a human-like path: a reach from home to just in front of the fingertips, then the
clothing part along each arm, ring centred on the limb axis, with a minimum-jerk progress and a slow,
small sway of the teacher's hand. The recorded poses carry sensor noise (Fig. 5: "the demonstration
trajectory is noisy due to sensor noise").

This module is the teacher (its path, the gripper orientation, the recording noise); the teaching run
itself — the robot's arms guided along the path while they hold the T-shirt, recorded from the arms'
``tip_pose()`` — is :func:`dressbot.tasks.tshirt.execution.teach_run`, on either robot backend.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dressbot.control.trajectory import minimum_jerk
from dressbot.core.errors import InputError
from dressbot.core.transforms import unit_quat_product
from dressbot.tasks.tshirt.mannequin import ArmGeometry

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class TeachParams:
    """The scripted teacher.

    Attributes:
        rate_hz: recording rate [Hz] (Baxter endpoint state: 100 Hz).
        reach_s: duration of the reaching part [s].
        clothing_s: duration of the clothing part [s].
        home_m: gripper-tip home position of the left arm [m] (right arm mirrored in y).
        pre_entry_m: distance of the ring centre in front of the fingertips at the end of the reach [m].
        goal_before_shoulder_m: where the ring centre ends, before the shoulder joint along the arm [m].
        sway_m: amplitude of the teacher's slow hand sway, each axis [m].
        sway_hz: frequency of the sway [Hz].
        record_noise_m: sigma of the recorded position noise [m].
        record_noise_rad: sigma of the recorded orientation noise [rad].
        hang_m: ring centre below the grasp point (the garment's hang) [m].
        approach_pitch_deg: the teacher holds the gripper's approach axis pitched down from the arm axis by
            this angle, in the vertical plane through the arm axis [deg] (see :func:`taught_approach`). 5 deg
            (chosen on the development seeds, docs/tshirt.md "Results, fifth session"): a teacher guiding
            Baxter's arm over the mannequin's hands keeps its wrist and forearm, which extend behind the
            gripper, above the hands it has passed; level (0 deg), a raised arm (+5 deg) rises into them.
    """

    rate_hz: float = 100.0
    reach_s: float = 3.0
    clothing_s: float = 8.0
    home_m: tuple[float, float, float] = (0.15, 0.30, 0.40)
    pre_entry_m: float = 0.02
    goal_before_shoulder_m: float = 0.06
    sway_m: float = 0.008
    sway_hz: float = 0.25
    record_noise_m: float = 0.002
    record_noise_rad: float = 0.01
    hang_m: float = 0.10
    approach_pitch_deg: float = 5.0


#: the reach ends with a straight line of this length along the gripper's approach axis [m] (choice: the
#: armhole arrives at the fingertips from in front of the hand, as a teacher would bring it)
REACH_APPROACH_M = 0.15
#: share of the reach time spent before that final straight approach
REACH_FIRST_FRACTION = 0.6


def reach_path(home: F64, start: F64, approach: F64, n: int) -> F64:
    """Reaching part, (n, 3) [m]: minimum-jerk from ``home`` to a pre-reach point ``REACH_APPROACH_M``
    behind ``start`` along ``approach`` (first ``REACH_FIRST_FRACTION`` of the samples), then a straight
    minimum-jerk line to ``start``. Sample k is at time k dt; ``start`` itself is the next sample (n)."""
    a = approach / np.linalg.norm(approach)
    pre = start - REACH_APPROACH_M * a
    n1 = max(1, int(round(REACH_FIRST_FRACTION * n)))
    u1 = minimum_jerk(np.arange(n1) / n1)
    u2 = minimum_jerk(np.arange(n - n1) / max(1, n - n1))
    return np.vstack([home + u1[:, None] * (pre - home), pre + u2[:, None] * (start - pre)])


def gripper_rotation(approach: F64) -> F64:
    """Gripper orientation (3, 3) with its z (approach) axis along ``approach`` and x pointing down-ish."""
    z = approach / np.linalg.norm(approach)
    down = np.array([0.0, 0.0, -1.0])
    x = down - (down @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def taught_approach(arm_axis: F64, pitch_deg: float) -> F64:
    """The taught gripper approach axis (3,): the arm axis (fingertips -> shoulder) pitched down by
    ``pitch_deg`` in the vertical plane through it. Baxter's hand, wrist and forearm extend behind the
    gripper along the reverse of this axis, so a pitch of phi lifts them ``L sin(phi)`` above the limb's line
    at a distance ``L`` behind the grasp (the hands the gripper has passed are there)."""
    if not (math.isfinite(pitch_deg) and abs(pitch_deg) < 90.0):
        raise InputError(f"approach_pitch_deg: expected a finite angle within (-90, 90) deg, got {pitch_deg}")
    a = np.asarray(arm_axis, dtype=float)
    a = a / np.linalg.norm(a)
    h = np.array([a[0], a[1], 0.0])
    nh = float(np.linalg.norm(h))
    if nh < 1e-9:
        raise InputError("arm_axis: a vertical arm has no pitch plane")
    h /= nh
    elev = float(np.arctan2(a[2], nh)) - np.radians(pitch_deg)
    return np.cos(elev) * h + np.array([0.0, 0.0, np.sin(elev)])


def teacher_path(arm: ArmGeometry, p: TeachParams, home: F64, rng: np.random.Generator) -> tuple[F64, F64, F64]:
    """Noise-free taught grasp-point path of one arm: times (n,), positions (n, 3), the gripper's approach
    axis (3,) (:func:`taught_approach`: the arm axis pitched down by ``p.approach_pitch_deg``). The reach ends
    along the approach axis; the clothing part runs along the arm axis."""
    dt = 1.0 / p.rate_hz
    n_r = int(round(p.reach_s * p.rate_hz))
    n_c = int(round(p.clothing_s * p.rate_hz)) + 1
    a = arm.segments[0].axis  # fingertips -> wrist: the direction of dressing
    lift = np.array([0.0, 0.0, p.hang_m])  # grasp is above the ring centre
    tip = arm.segments[0].tip_array
    pre = tip - p.pre_entry_m * a + lift
    total = arm.length_m - p.goal_before_shoulder_m
    goal = tip + total * a + lift
    t_r = np.arange(n_r) * dt
    approach = taught_approach(a, p.approach_pitch_deg)
    reach = reach_path(home, pre, approach, n_r)
    t_c = np.arange(n_c) * dt
    u = minimum_jerk(t_c / p.clothing_s)
    cloth = pre + u[:, None] * (goal - pre)
    phase0 = rng.uniform(0, 2 * np.pi, size=3)
    envelope = np.sin(np.pi * u)  # the sway is zero at the start and the end of the movement
    sway = p.sway_m * envelope[:, None] * np.sin(2 * np.pi * p.sway_hz * t_c[:, None] + phase0)
    sway -= (sway @ a)[:, None] * a  # lateral only
    cloth = cloth + sway
    t = np.r_[t_r, p.reach_s + t_c]
    return t, np.vstack([reach, cloth]), approach


def add_recording_noise(p_m: F64, q_wxyz: F64, params: TeachParams, rng: np.random.Generator) -> tuple[F64, F64]:
    """The recorded demonstration of one arm: true tip positions (n, 3) [m] and orientations (n, 4) (w, x, y, z)
    plus the recording noise (Fig. 5: "noisy due to sensor noise"): N(0, ``record_noise_m``) per position
    axis, and a rotation by a random rotation vector N(0, ``record_noise_rad``) per axis; w >= 0."""
    n = p_m.shape[0]
    P = p_m + rng.normal(0.0, params.record_noise_m, size=p_m.shape)
    rv = rng.normal(0.0, params.record_noise_rad, size=(n, 3))
    ang = np.linalg.norm(rv, axis=1)
    axis = rv / np.maximum(ang, 1e-12)[:, None]
    dq = np.c_[np.cos(ang / 2), axis * np.sin(ang / 2)[:, None]]
    return P, unit_quat_product(dq, q_wxyz)


__all__ = ["REACH_APPROACH_M", "REACH_FIRST_FRACTION", "TeachParams", "add_recording_noise", "gripper_rotation",
           "reach_path", "taught_approach", "teacher_path"]

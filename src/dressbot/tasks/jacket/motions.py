"""Poses of the top-view user: random training movements and the test Motions A-D (seed 003, §IV-A).

Random training poses are uniform in the :class:`~dressbot.humans.UpperBody`'s joint ranges (§IV-A
random movements), keeping the hands in the head camera's view; test Motions A-D are described by four
angles per arm and mapped to its joints (:meth:`~dressbot.humans.UpperBody.q_from_arm_angles`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.humans import ARM_JOINTS, ArmRanges, UpperBody
from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.topview import TopViewCameraConfig

F64 = NDArray[np.float64]

#: the four angles per arm that describe Motions A-D (see ``UpperBody.q_from_arm_angles``)
ARM_ANGLES = ("elevation", "horizontal", "rotation", "elbow")
MOTIONS = ("A", "B", "C", "D")


def hands_in_view(body: UpperBody, q: ArrayLike, camera: TopViewCameraConfig) -> NDArray[np.bool_]:
    """(n,) both hand centres of ``body`` at joint vectors q (n, n_joints) project into the camera image."""
    centres = body.part_centres(q)[:, [PARTS.index("l_hand"), PARTS.index("r_hand")]]
    T = np.linalg.inv(camera.T_robot_camera())
    p = centres @ T[:3, :3].T + T[:3, 3]
    K = camera.K()
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * p[..., 0] / p[..., 2] + K[0, 2]
        v = K[1, 1] * p[..., 1] / p[..., 2] + K[1, 2]
    ok = (p[..., 2] > 0.1) & (u >= 0) & (u <= camera.width - 1) & (v >= 0) & (v <= camera.height - 1)
    out: NDArray[np.bool_] = np.all(ok, axis=-1)
    return out


def random_poses(body: UpperBody, n: int, rng: np.random.Generator,
                 camera: TopViewCameraConfig | None = None) -> F64:
    """``n`` random training poses (n, n_joints) (§IV-A random movements).

    Uniform in the body's (narrowed) joint ranges, keeping poses with no arm inside the trunk
    (``UpperBody.arm_in_trunk``) and, if ``camera`` is given, both hands in its image ("a user is
    allowed to move both arms freely within the working range of the camera", §III-A).
    """
    out: list[F64] = []
    got = 0
    while got < n:
        Q = body.sample_q(rng, max(64, 2 * (n - got)))
        ok = ~np.asarray(body.arm_in_trunk(Q), dtype=bool)
        if camera is not None:
            ok &= hands_in_view(body, Q, camera)
        out.append(Q[ok])
        got += int(ok.sum())
    return np.concatenate(out)[:n]


def motion_angles(motion: str, n: int, rng: np.random.Generator) -> F64:
    """Four arm angles (n, 4) (elevation, horizontal, rotation, elbow) [rad] of one test motion of §IV-A.

    Two cycles with a random phase.  Amplitudes keep the hands mostly inside the head camera's view
    ("within the working range of the camera", §III-A): elbows bent, arms in front of the body.

    A: arms move left-right (horizontal angle sweeps);
    B: forward-backward (elbow flexion / reach in front);
    C: up-down (elevation sweeps);
    D: vertical circles (elevation and horizontal angle in quadrature).
    """
    if motion not in MOTIONS:
        raise InputError(f"motion: {motion!r} is not one of {', '.join(MOTIONS)}")
    phase = rng.uniform(0, 2 * math.pi)
    s = np.linspace(0.0, 4 * math.pi, n) + phase
    deg = np.radians
    arm = np.zeros((n, 4))
    if motion == "A":
        arm[:, 0] = deg(60)
        arm[:, 1] = deg(15) + deg(35) * np.sin(s)
        arm[:, 3] = deg(60)
    elif motion == "B":
        arm[:, 0] = deg(50) + deg(10) * np.sin(s)
        arm[:, 1] = deg(20)
        arm[:, 3] = deg(70) + deg(40) * np.sin(s)
    elif motion == "C":
        arm[:, 0] = deg(60) + deg(35) * np.sin(s)
        arm[:, 1] = deg(25)
        arm[:, 3] = deg(50)
    else:
        arm[:, 0] = deg(60) + deg(20) * np.sin(s)
        arm[:, 1] = deg(20) + deg(20) * np.cos(s)
        arm[:, 3] = deg(50)
    return arm


def healthy_ranges(body: UpperBody) -> F64:
    """(n_joints, 2) joint ranges [rad] of ``body`` without any arm limitation (AAOS ranges of
    :class:`~dressbot.humans.arm.ArmRanges`, the body's own for non-arm joints)."""
    out = body.joint_ranges()
    healthy = ArmRanges()
    for i, name in enumerate(body.joint_names):
        side, _, joint = name.partition("_")
        if side in ("left", "right") and joint in ARM_JOINTS:
            out[i] = healthy.get(joint)
    return out


def range_use(body: UpperBody, q: ArrayLike) -> F64:
    """Fraction of the range each joint uses (n, n_joints) or (n_joints,) [-]: ``q / upper`` for q >= 0
    and ``q / lower`` for q < 0: 0 at the neutral pose (arm hanging, elbow straight), 1 at a limit
    (inf on a side where the range does not extend past 0)."""
    Q = np.asarray(q, dtype=float)
    lo, hi = body.joint_ranges().T
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(Q >= 0, np.where(hi > 0, Q / hi, np.inf), np.where(lo < 0, Q / lo, np.inf))
    out: F64 = np.where(Q == 0, 0.0, u)
    return out


def iso_range_use(body: UpperBody, q_healthy: ArrayLike) -> F64:
    """Joint vectors of a user with narrowed ranges who moves as a healthy person would, at the same
    fraction of their own range (our model of a pretended or real limitation, docs/jacket.md).

    Every joint excursion from the neutral pose (0: arm hanging, elbow straight) is scaled by the ratio
    of the user's limit to the healthy limit on that side (``upper / upper_healthy`` for q > 0,
    ``lower / lower_healthy`` for q < 0), so the user's range use (:func:`range_use`) equals the healthy
    one's: a healthy motion that stays inside the healthy ranges stays inside the user's, as a smooth
    waveform with its amplitude reduced (no clipping, so no samples piling up at a limit). A healthy
    body (level 0) moves exactly as ``q_healthy``.

    Args:
        body: the user (possibly limited).
        q_healthy: (n, n_joints) or (n_joints,) joint vectors of the healthy motion [rad].
    """
    Q = np.asarray(q_healthy, dtype=float)
    lo, hi = body.joint_ranges().T
    lo_h, hi_h = healthy_ranges(body).T
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(hi_h > 0, np.clip(hi, 0.0, None) / hi_h, 1.0)
        down = np.where(lo_h < 0, np.clip(lo, None, 0.0) / lo_h, 1.0)
    out: F64 = np.where(Q >= 0, Q * up, Q * down)
    return out


def motion_poses(motion: str, n: int, body: UpperBody, rng: np.random.Generator,
                 jitter_deg: float = 2.0) -> F64:
    """Joint vectors (n, n_joints) of one test motion (:func:`motion_angles`, both arms alike).

    The angles are mapped to the joints of a healthy arm, every joint gets a small per-frame jitter
    (``jitter_deg``, so the repetitions differ), and a limited arm performs the motion at the same
    fraction of its own range (:func:`iso_range_use`): the limitation changes every motion at every
    level, and every frame lies inside the user's joint ranges (not clipped; tested).
    """
    arm = motion_angles(motion, n, rng)
    q = body.q_from_arm_angles(arm, arm) + rng.normal(0.0, math.radians(jitter_deg), (n, body.n_joints))
    return iso_range_use(body, q)

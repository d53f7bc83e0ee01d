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
from dressbot.humans import UpperBody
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


def motion_poses(motion: str, n: int, body: UpperBody, rng: np.random.Generator,
                 jitter_deg: float = 2.0) -> F64:
    """Joint vectors (n, n_joints) of one test motion (:func:`motion_angles`, both arms alike).

    The angles are mapped to the body's joints, every joint gets a small per-frame jitter
    (``jitter_deg``, so the repetitions differ) and the result is clipped to the body's ranges (a
    limited right arm stops at its limits).
    """
    arm = motion_angles(motion, n, rng)
    q = body.q_from_arm_angles(arm, arm) + rng.normal(0.0, math.radians(jitter_deg), (n, body.n_joints))
    return body.clip_q(q)

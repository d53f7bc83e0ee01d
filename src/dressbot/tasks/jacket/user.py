"""The simulated user of the jacket trials: start posture, reaching, and their body in the scene.

The user (``dressbot.humans.UpperBody`` in the robot frame, :func:`~dressbot.tasks.jacket.topview.
topview_user`) sits with their back to Baxter. They act twice (seed 003, §III-C): after step 2 they
reach into the right armhole; after step 6 they pull the left arm back into the left armhole. Both are
:func:`user_reach` within their real (possibly limited) joint ranges. :class:`SimulatedUser` keeps the
pose, poses the person in the simulated scene (``robot.sim.set_joint_positions``: scene set-up, not a
robot action) and offers the arms to the garment model in the world frame
(:class:`~dressbot.garments.jacket.ArmChainSource`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from dressbot.core.geometry import BodyCapsule
from dressbot.garments.jacket import ARMHOLE_POINT_ON_UPPER_ARM
from dressbot.humans import UpperBody
from dressbot.sim.interfaces import Pose

F64 = NDArray[np.float64]

#: the start posture's four arm angles (elevation, horizontal, rotation, elbow) [deg]: arms raised forward
#: and out, hands in the head camera's view
RELAXED_ARM_ANGLES_DEG = (55.0, 40.0, 0.0, 25.0)


def relaxed_pose(body: UpperBody, rng: np.random.Generator, jitter_deg: float) -> F64:
    """Start posture (n_joints,) [rad]: ``RELAXED_ARM_ANGLES_DEG`` on both arms plus normal jitter of
    ``jitter_deg`` [deg] on every joint, clipped to the user's ranges.

    This is the posture the user takes for the head camera, inside the limited ranges at every level
    (right shoulder flexion ~48 deg, abduction ~32 deg, below the level-1 maxima of 70 / 60 deg), so it is
    not scaled like the motions (:func:`~dressbot.tasks.jacket.motions.iso_range_use`): held at the same
    fraction of a level-1 range, the right hand came so low that the forest's start-frame estimate of it
    failed (median error 0.87 m; docs/jacket.md, 2026-12-22).
    """
    arm = np.radians(RELAXED_ARM_ANGLES_DEG)
    q = body.q_from_arm_angles(arm, arm) + rng.normal(0, math.radians(jitter_deg), body.n_joints)
    return body.clip_q(q)


def user_mjcf(body: UpperBody, p_world_robot_m: ArrayLike) -> str:
    """MJCF of the user (``body.mjcf``, visual geoms) under a body at the robot base position
    ``p_world_robot_m`` (3,) [m] (``body`` is placed in the robot frame)."""
    p = np.asarray(p_world_robot_m, dtype=float)
    # the seated user does not collide yet: on main after issue 16's jacket changes every trial's first arm
    # move presses the left gripper into the user (75 N at 1.76 s on seeds 0-5, naive, level 0; before them
    # seeds 3 and 4 stopped), so the arm motions must first keep clear of the user's body (issue 12)
    return f'<body name="jacket_user" pos="{p[0]} {p[1]} {p[2]}">' + body.mjcf(collisions=True) + "</body>"


def arm_chain(body: UpperBody, q: F64, side: str = "right") -> list[BodyCapsule]:
    """Hand, forearm, upper arm capsules (base towards the shoulder, tip towards the fingers) [m], robot
    frame: ``UpperBody.arm_capsules``."""
    caps = body.arm_capsules(side, q)
    return [caps["hand"], caps["forearm"], caps["upper_arm"]]


class ReachResult(NamedTuple):
    """Outcome of :func:`user_reach`: the new joint vector (n_joints,) [rad], the remaining distance [m],
    the joint travel of that arm [rad] and the largest fraction of a joint range used."""

    q: F64
    residual_m: float
    joint_travel_rad: float
    range_used: float


def user_reach(body: UpperBody, q: F64, target: F64, side: str = "right",
               with_part: str = "hand") -> ReachResult:
    """The user moves one arm so that ``with_part`` comes to ``target`` (3,) [m, robot frame], within the
    body's joint ranges.

    ``with_part="hand"``: the hand's centre (mid wrist-fingertip) goes to the target (reaching into the
    right armhole).  ``"upper_arm"``: the upper arm's armhole point (``ARMHOLE_POINT_ON_UPPER_ARM`` of
    the way from the shoulder to the elbow) goes to the target (pulling the left arm back into the left
    armhole).  Minimises distance^2 + 1e-3 |q - q0|^2 over that arm's joints (L-BFGS-B, the
    ``UpperBody``'s (narrowed) joint ranges as bounds; a healthy shoulder extends up to 60 deg).
    """
    cols = [i for i, name in enumerate(body.joint_names) if name.startswith(f"{side}_")]
    lo_hi = body.joint_ranges()[cols]
    q0 = q.copy()

    def point(qa: F64) -> F64:
        qq = q0.copy()
        qq[cols] = qa
        pts = body.points(qq)
        if with_part == "hand":
            out: F64 = 0.5 * (pts[f"{side}_wrist"] + pts[f"{side}_fingertip"])
            return out
        a, b = pts[f"{side}_shoulder"], pts[f"{side}_elbow"]
        out = a + ARMHOLE_POINT_ON_UPPER_ARM * (b - a)
        return out

    def cost(qa: F64) -> float:
        d = point(qa) - target
        return float(d @ d + 1e-3 * np.sum((qa - q0[cols]) ** 2))

    res = minimize(cost, np.clip(q0[cols], lo_hi[:, 0], lo_hi[:, 1]), method="L-BFGS-B",
                   bounds=[tuple(b) for b in lo_hi], options={"maxiter": 200})
    qn = q0.copy()
    qn[cols] = res.x
    span = lo_hi[:, 1] - lo_hi[:, 0]
    used = float(np.max(np.abs(res.x - lo_hi[:, 0]) / np.maximum(span, 1e-9)))
    return ReachResult(qn, float(np.linalg.norm(point(res.x) - target)), float(np.linalg.norm(res.x - q0[cols])),
                       used)


class SimulatedUser:
    """The user's body and pose in a simulated scene (an :class:`~dressbot.garments.jacket.ArmChainSource`).

    Args:
        body: the user, robot frame.
        q: initial joint vector (n_joints,) [rad].
        base: pose of the robot base in the world (``robot.base_pose()``): body frame -> world.
        sim: ``robot.sim`` (its ``set_joint_positions`` poses the person in the scene), or None.
    """

    def __init__(self, body: UpperBody, q: ArrayLike, base: Pose, sim: Any = None) -> None:
        self.body = body
        self.base = Pose(np.asarray(base.p, dtype=float).copy(), np.asarray(base.R, dtype=float).copy())
        self._sim = sim
        self._versions = {"left": 0, "right": 0}
        self.q = np.asarray(q, dtype=float).copy()
        self._chains: dict[str, list[BodyCapsule]] = {}
        self._pose_scene()

    def _pose_scene(self) -> None:
        self._chains.clear()
        if self._sim is not None and self._sim.world is not None:
            self._sim.set_joint_positions(self.body.qpos_dict(self.q))

    def set_pose(self, q: ArrayLike) -> None:
        """Move to joint vector ``q`` (n_joints,) [rad]; the arms that moved get a new pose version."""
        qn = np.asarray(q, dtype=float).copy()
        for side in self._versions:
            cols = [i for i, n in enumerate(self.body.joint_names) if n.startswith(f"{side}_")]
            if not np.array_equal(qn[cols], self.q[cols]):
                self._versions[side] += 1
        self.q = qn
        self._pose_scene()

    def to_robot(self, p_world_m: ArrayLike) -> F64:
        """World point (3,) [m] -> the robot (body) frame."""
        out: F64 = self.base.R.T @ (np.asarray(p_world_m, dtype=float) - self.base.p)
        return out

    def reach(self, target_world_m: ArrayLike, side: str, with_part: str = "hand") -> ReachResult:
        """Reach with arm ``side`` so that ``with_part`` comes to ``target_world_m`` (3,) [m], and take
        that pose (:func:`user_reach`)."""
        res = user_reach(self.body, self.q, self.to_robot(target_world_m), side, with_part)
        self.set_pose(res.q)
        return res

    # -- ArmChainSource (world frame)
    def arm_chain(self, side: str) -> list[BodyCapsule]:
        if side not in self._chains:
            R, p = self.base.R, self.base.p

            def world(c: BodyCapsule) -> BodyCapsule:
                b, t = R @ c.base_array + p, R @ c.tip_array + p
                return BodyCapsule(c.name, (float(b[0]), float(b[1]), float(b[2])),
                                   (float(t[0]), float(t[1]), float(t[2])), c.radius_m)

            self._chains[side] = [world(c) for c in arm_chain(self.body, self.q, side)]
        return self._chains[side]

    def pose_version(self, side: str) -> int:
        return self._versions[side]

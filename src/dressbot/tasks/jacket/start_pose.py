"""Step 0 of a jacket trial: the one pose estimate of the user, from the head camera's start frame.

The arms occlude the camera once they move, so the eight joints are estimated once, before step 1
(the paper's assumption): depth frame -> foreground -> forest labels (or, in the oracle ablation, the
renderer's true labels of the same frame) -> joints in the robot frame (seed 003, §III-A).
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.perception.body_parts import UpperBodyPoseEstimator, extract_foreground, extract_joints
from dressbot.perception.part_labels import PARTS
from dressbot.sim.interfaces import CameraInterface, Pose
from dressbot.tasks.jacket.table2 import calibrate_head
from dressbot.tasks.jacket.topview import TopViewCameraConfig, topview_user

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

#: a right-hand estimate farther than the forearm-to-hand centroid distance plus this from the forearm
#: estimate is not the right hand [m]: our choice, above the 5-15 cm errors of the part centroids
#: (docs/jacket.md); measured 0.66-0.79 m on the mislabelled start frames of dev study 8 (fifth session)
HAND_CONSISTENCY_TOL_M = 0.15


def camera_in_robot_frame(camera: CameraInterface, base: Pose) -> F64:
    """Pose (4, 4) of ``camera``'s optical frame in the robot base frame (``base``: the base in the world)."""
    T_world_robot = np.eye(4)
    T_world_robot[:3, :3], T_world_robot[:3, 3] = base.R, base.p
    out: F64 = np.linalg.inv(T_world_robot) @ camera.T_world_camera
    return out


def estimate_start_joints(camera: CameraInterface, base: Pose, forest: Any, training_camera: TopViewCameraConfig,
                          body_size: str, true_labels: NDArray[np.int8] | None = None) -> F64:
    """The eight joints (8, 3) [m, robot frame] from one depth frame of ``camera`` (NaN: part not seen).

    Args:
        camera: the head camera.
        base: the robot base pose in the world (``robot.base_pose()``).
        forest: the trained body-part forest.
        training_camera: the camera the forest was trained with (its head calibration is reused).
        body_size: the user's size preset (head filter calibration).
        true_labels: oracle ablation: (H, W) true part labels of the same frame, used in place of the
            forest's (same foreground, centroid and depth extraction).
    """
    T_rc = camera_in_robot_frame(camera, base)
    K = camera.K
    if not np.allclose(T_rc, training_camera.T_robot_camera(), atol=1e-3) or not np.allclose(
            K, training_camera.K(), atol=1e-3):
        log.warning("the scene's head camera differs from the training camera; using the scene's")
    depth = camera.depth()
    est = UpperBodyPoseEstimator(forest, K, T_rc, calibrate_head(training_camera, body_size))
    if true_labels is None:
        joints: F64 = est.estimate(depth).p_robot_m
        return joints
    dep, fg = extract_foreground(depth, K, T_rc, est.head)
    out: F64 = extract_joints(np.where(fg, true_labels, -1), dep, K, T_rc).p_robot_m
    return out


class HandCheck(NamedTuple):
    """:func:`check_right_hand`'s outcome: the joints (8, 3) [m] (robot frame), whether the right hand was
    replaced, and the estimated hand's distance from the forearm estimate [m]."""

    joints: F64
    replaced: bool
    hand_forearm_m: float


def check_right_hand(joints_robot: F64, body_size: str, tol_m: float = HAND_CONSISTENCY_TOL_M) -> HandCheck:
    """Keep the right-hand estimate only if it can be the hand of the estimated forearm.

    The hand's centroid lies about half a forearm plus half a hand from the forearm's (the body size's
    segment lengths, ``humans.anthropometry``). A start frame whose right hand is hidden (hanging below
    the forearm, out of the top view) lets the forest's few ``r_hand`` pixels on the other hand win the
    centroid: dev study 8 estimated the right hand at y = +0.45 m, on the user's left (truth -0.41 m), and
    the step-2 goal there is out of the right arm's reach (``UnreachableError``, fifth session). An
    estimate farther than that distance plus ``tol_m`` from the forearm is replaced by the hand continued
    along the upper arm -> forearm line (centroid spacing from the same lengths); a missing upper arm or
    forearm leaves the joints as they are.
    """
    J = np.array(joints_robot, dtype=float, copy=True)
    hand, fore, upper = (J[PARTS.index(n)] for n in ("r_hand", "r_forearm", "r_upper_arm"))
    if not (np.all(np.isfinite(hand)) and np.all(np.isfinite(fore))):
        return HandCheck(J, False, float("nan"))
    size = topview_user(body_size).size
    fore_to_hand = 0.5 * (size.forearm_length_m + size.hand_length_m)
    gap = float(np.linalg.norm(hand - fore))
    if gap <= fore_to_hand + tol_m or not np.all(np.isfinite(upper)):
        return HandCheck(J, False, gap)
    v = fore - upper
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        return HandCheck(J, False, gap)
    J[PARTS.index("r_hand")] = fore + fore_to_hand * v / n
    return HandCheck(J, True, gap)

"""Step 0 of a jacket trial: the one pose estimate of the user, from the head camera's start frame.

The arms occlude the camera once they move, so the eight joints are estimated once, before step 1
(the paper's assumption): depth frame -> foreground -> forest labels (or, in the oracle ablation, the
renderer's true labels of the same frame) -> joints in the robot frame (seed 003, §III-A).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.perception.body_parts import UpperBodyPoseEstimator, extract_foreground, extract_joints
from dressbot.sim.interfaces import CameraInterface, Pose
from dressbot.tasks.jacket.table2 import calibrate_head
from dressbot.tasks.jacket.topview import TopViewCameraConfig

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]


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

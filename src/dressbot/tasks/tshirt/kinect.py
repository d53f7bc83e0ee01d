"""A Kinect v2-like depth camera on Baxter's head, calibration to the robot, and landmark picking.

The camera is any :class:`~dressbot.sim.interfaces.CameraInterface` (in simulation the scene's rendered
``kinect2``, :mod:`dressbot.tasks.tshirt.scene`): a pixel's depth is the first surface along its ray, so a
click on the wrist returns a point on the arm's surface facing the camera, not the joint centre — as on
the real point cloud. Kinect v2 depth camera: 512 x 424 px, ~70.6 x 60 deg field of view (fx = fy ~ 365 px),
depth noise (Gaussian, sigma given in :class:`KinectParams`).

Seed 001, §3.2: the wrist and shoulder are picked by clicking on the point cloud, and the points are
mapped to the robot frame with an absolute-orientation calibration from points seen by both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import PerceptionError
from dressbot.core.transforms import invert_transform, make_transform, rot_y, transform_points
from dressbot.perception.calibration import Calibration, absolute_orientation
from dressbot.perception.point_picking import click_pixel, deproject, pick_point, project
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin

if TYPE_CHECKING:
    from dressbot.sim.interfaces import CameraInterface
    from dressbot.tasks.tshirt.scene import CalibrationMarker

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class KinectParams:
    """Kinect v2 depth camera model and the calibration/picking protocol.

    Attributes:
        width, height: depth image size [px] (Kinect v2: 512 x 424).
        fx_px, fy_px, cx_px, cy_px: pinhole intrinsics [px] (Kinect v2 depth: ~365, 365, 256, 212).
        position_m: optical centre in the robot base frame [m] (on Baxter's head display).
        pitch_down_deg: downward tilt of the optical axis [deg].
        depth_noise_m: depth noise sigma [m] (Kinect v2 ~1-3 mm at 1 m; 3 mm chosen).
        click_noise_px: sigma of where a click lands around the aimed pixel [px].
        n_calibration_points: points collected with the gripper for the calibration.
        fk_noise_m: robot-side position error of each calibration point [m].
    """

    width: int = 512
    height: int = 424
    fx_px: float = 365.0
    fy_px: float = 365.0
    cx_px: float = 256.0
    cy_px: float = 212.0
    position_m: tuple[float, float, float] = (0.26, 0.0, 0.81)
    pitch_down_deg: float = 50.0
    depth_noise_m: float = 0.003
    click_noise_px: float = 2.0
    n_calibration_points: int = 10
    fk_noise_m: float = 0.001

    @property
    def K(self) -> F64:
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    def T_robot_camera(self) -> F64:
        """True camera pose in the robot frame (optical: z forward, x right, y down)."""
        # optical axes for a camera looking along robot +x: z_opt = +x, x_opt = -y, y_opt = -z
        R0 = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        R = rot_y(np.radians(self.pitch_down_deg)) @ R0
        return make_transform(R, np.asarray(self.position_m, dtype=float))


def calibration_points(cam: KinectParams, rng: np.random.Generator) -> F64:
    """Where the gripper holds the marker for the calibration (n, 3), robot base frame [m]: scattered in
    front of the robot, ``cam.n_calibration_points`` of them."""
    n = cam.n_calibration_points
    return np.c_[rng.uniform(0.4, 0.9, n), rng.uniform(-0.35, 0.35, n), rng.uniform(-0.05, 0.35, n)]


#: fewest marker pixels that count as a detection (a 2 cm ball at 1.2 m covers ~90 px here)
MIN_MARKER_PIXELS = 12
#: pixels this close to the marker's centroid give its front depth [px]
CENTRE_RADIUS_PX = 2.0


def detect_marker(rgb: NDArray[np.uint8], depth: NDArray[np.floating], K: F64, paint: tuple[int, int, int],
                  radius_m: float) -> F64 | None:
    """The marker ball's centre (3,) in the camera frame [m] from one RGB-D frame, or None if not seen.

    Pixels of the marker's hue (:func:`dressbot.perception.glove_features.paint_mask`, the shared HSV
    test); the centroid pixel is deprojected at the median depth of the marker pixels within
    :data:`CENTRE_RADIUS_PX` of it (the ball's front point) and pushed along the viewing ray by the ball's
    radius (the robot knows the marker's size). A marker with fewer than :data:`MIN_MARKER_PIXELS` pixels
    with depth is not seen (occluded or out of view).
    """
    from dressbot.perception.glove_features import paint_mask

    mask = paint_mask(rgb, paint) & (depth > 0)
    v, u = np.nonzero(mask)
    if u.size < MIN_MARKER_PIXELS:
        return None
    uv = np.array([[u.mean(), v.mean()]])
    # the disc's centre pixels see the ball's front point (the nearest part of the cap)
    centre = (u - uv[0, 0]) ** 2 + (v - uv[0, 1]) ** 2 <= CENTRE_RADIUS_PX ** 2
    z = depth[v[centre], u[centre]] if np.any(centre) else depth[v, u]
    p = deproject(K, uv, np.array([float(np.median(z))]))[0]
    return p + radius_m * p / float(np.linalg.norm(p))


def calibrate(camera: CameraInterface, marker: CalibrationMarker, cam: KinectParams,
              rng: np.random.Generator) -> Calibration:
    """Kinect-to-Baxter calibration (seed 001 §3.2), from rendered images.

    The gripper holds the marker at :func:`calibration_points`; the robot knows each point from forward
    kinematics (with ``fk_noise_m``); the camera renders the scene with the marker there and detects it
    (:func:`detect_marker`, depth with ``depth_noise_m``); Horn's method aligns the points both saw. A point
    the camera does not see is skipped; fewer than 3 is a :class:`~dressbot.core.errors.PerceptionError`.
    The marker is hidden again afterwards.
    """
    p_robot = calibration_points(cam, rng)
    K = np.asarray(camera.K, dtype=float)
    seen_cam, seen_robot = [], []
    try:
        for p in p_robot:
            marker.place(p)
            rgb, depth = camera.rgbd()
            d = np.asarray(depth, dtype=float)
            hit = d > 0
            if cam.depth_noise_m > 0:
                d[hit] += rng.normal(0.0, cam.depth_noise_m, size=int(hit.sum()))
            found = detect_marker(np.asarray(rgb), d, K, marker.rgb, marker.radius_m)
            if found is not None:
                seen_cam.append(found)
                seen_robot.append(p + rng.normal(0.0, cam.fk_noise_m, size=3))
    finally:
        marker.hide()
    if len(seen_cam) < 3:
        raise PerceptionError(f"calibration: the camera saw the marker at {len(seen_cam)} of {len(p_robot)} points "
                              "(need 3)", hint="is the marker's workspace in the camera's view?")
    return absolute_orientation(np.asarray(seen_cam), np.asarray(seen_robot))


def pick_landmark(
    depth_clean: NDArray[np.floating],
    K: F64,
    T_robot_camera: F64,
    p_robot_joint: F64,
    calibration: Calibration,
    cam: KinectParams,
    rng: np.random.Generator,
) -> F64:
    """Click one joint in a full noise-free depth image (H, W) [m] of any camera; returns the robot-frame point."""
    p_cam = transform_points(invert_transform(T_robot_camera), p_robot_joint[None, :])[0]
    noisy = depth_clean.copy()
    hit = noisy > 0
    if cam.depth_noise_m > 0:
        noisy[hit] += rng.normal(0.0, cam.depth_noise_m, size=int(hit.sum()))
    # aim within a window around the joint's projection (the user looks there)
    uv_c, _ = project(K, p_cam[None, :])
    hw = 40
    h, w = depth_clean.shape
    u0 = int(np.clip(round(uv_c[0, 0]) - hw, 0, w - 1))
    v0 = int(np.clip(round(uv_c[0, 1]) - hw, 0, h - 1))
    win = depth_clean[v0 : v0 + 2 * hw + 1, u0 : u0 + 2 * hw + 1]
    uv = aim_pixel(_off_edges(win), K, p_cam, u0, v0)
    picked = pick_point(noisy, K, click_pixel(uv, cam.click_noise_px, rng))
    return calibration.apply(picked.p_camera)


def _off_edges(depth: NDArray[np.floating], jump_m: float = 0.05, margin_px: int = 5) -> NDArray[np.floating]:
    """``depth`` with pixels within ``margin_px`` of a depth jump > ``jump_m`` set to 0 (no return).

    In a rendered image the background (floor, walls) returns depth too, so a click that the pixel
    noise pushes over a silhouette edge would read the background. A user clicks a joint on the body,
    not on its outline: the aimed pixel is chosen among pixels away from depth discontinuities.
    """
    import cv2

    k = np.ones((2 * margin_px + 1, 2 * margin_px + 1), np.uint8)
    d = depth.astype(np.float32)
    spread = cv2.dilate(d, k) - cv2.erode(d, k)
    out = depth.copy()
    out[spread > jump_m] = 0.0
    return out


def aim_pixel(depth_clean: NDArray[np.floating], K: F64, p_camera_joint: F64, u0: int = 0, v0: int = 0) -> F64:
    """The pixel a user aims at for a joint: the visible surface point nearest to the joint centre.

    In a point-cloud viewer one clicks the displayed point that is on the joint, i.e. the surface
    point closest to it (a joint centre itself is inside the body and may be hidden behind a limb).
    ``depth_clean`` is a noise-free depth window (H, W) [m] whose top-left pixel is ``(u0, v0)``; ``K`` (3, 3).
    """
    v, u = np.nonzero(depth_clean > 0)
    if u.size == 0:
        raise PerceptionError("no surface visible around the landmark", hint="is the mannequin in view?")
    pts = deproject(K, np.c_[u + u0, v + v0], depth_clean[v, u])
    k = int(np.argmin(np.sum((pts - p_camera_joint) ** 2, axis=1)))
    return np.array([u[k] + u0, v[k] + v0], dtype=float)




class Landmarks(NamedTuple):
    """Perceived wrist and shoulder points per arm in the robot base frame [m], and the calibration.

    ``true_points`` are the mannequin's joint centres (what the simulated user aims at; an evaluation
    quantity, not used by the robot)."""

    points: dict[str, dict[str, F64]]
    true_points: dict[str, dict[str, F64]]
    calibration: Calibration

    def error_m(self) -> float:
        """Largest distance between a perceived landmark and the true joint centre [m]."""
        return max(float(np.linalg.norm(self.points[a][k] - self.true_points[a][k]))
                   for a in self.points for k in self.points[a])


def perceive_landmarks(camera: CameraInterface, T_world_base: F64, mannequin: Mannequin, cam: KinectParams,
                       rng: np.random.Generator, marker: CalibrationMarker) -> Landmarks:
    """Calibrate ``camera`` to the robot and click both arms' wrist and shoulder in one depth image.

    Args:
        camera: the Kinect (its intrinsics ``K``, pose ``T_world_camera`` and one ``depth()`` image).
        T_world_base: pose (4, 4) of the robot base frame in the world (``Robot.base_pose()``).
        mannequin: the person in the robot base frame: where the simulated user aims (its joint centres).
        cam: the calibration and clicking protocol (noise levels, number of calibration points).
        rng: noise of the calibration and the clicks.
        marker: the calibration marker in the scene (rendered and detected, :func:`calibrate`).

    The camera's true pose is used only to place the simulated user's aim (where the joint appears) and to
    report the errors; the robot-frame points come from the calibration.
    """
    T_robot_cam = invert_transform(np.asarray(T_world_base, dtype=float)) @ np.asarray(camera.T_world_camera)
    K = np.asarray(camera.K, dtype=float)
    cal = calibrate(camera, marker, cam, rng)
    depth = camera.depth()  # float32 [m]; the landmark image (the marker is hidden)
    true = {a: {k: np.asarray(getattr(mannequin.arms[a], k), dtype=float).copy() for k in ("wrist", "shoulder")}
            for a in ARMS}
    points = {a: {k: pick_landmark(depth, K, T_robot_cam, true[a][k], cal, cam, rng) for k in ("wrist", "shoulder")}
              for a in ARMS}
    return Landmarks(points, true, cal)

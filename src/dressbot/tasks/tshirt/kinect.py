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


def calibrate(
    cam: KinectParams,
    rng: np.random.Generator,
    K: F64 | None = None,
    T_robot_camera: F64 | None = None,
) -> Calibration:
    """Kinect-to-Baxter calibration (seed 001 §3.2): the gripper holds a marker at scattered points in
    front of the robot; the robot knows them from forward kinematics (with ``fk_noise_m``), the camera
    picks the marker's pixel (click noise) and depth (depth noise); Horn's method aligns the two sets.

    ``K`` and ``T_robot_camera`` default to ``cam``'s; the simulated world passes its camera's."""
    Km = cam.K if K is None else K
    T = cam.T_robot_camera() if T_robot_camera is None else T_robot_camera
    n = cam.n_calibration_points
    p_robot = np.c_[rng.uniform(0.4, 0.9, n), rng.uniform(-0.35, 0.35, n), rng.uniform(-0.05, 0.35, n)]
    p_cam_true = transform_points(invert_transform(T), p_robot)
    uv, z = project(Km, p_cam_true)
    p_cam = []
    for i in range(n):
        uv_click = click_pixel(uv[i], cam.click_noise_px, rng)
        depth = z[i] + rng.normal(0.0, cam.depth_noise_m)
        p_cam.append(deproject(Km, uv_click, depth)[0])
    p_robot_meas = p_robot + rng.normal(0.0, cam.fk_noise_m, size=p_robot.shape)
    return absolute_orientation(np.asarray(p_cam), p_robot_meas)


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
                       rng: np.random.Generator) -> Landmarks:
    """Calibrate ``camera`` to the robot and click both arms' wrist and shoulder in one depth image.

    Args:
        camera: the Kinect (its intrinsics ``K``, pose ``T_world_camera`` and one ``depth()`` image).
        T_world_base: pose (4, 4) of the robot base frame in the world (``Robot.base_pose()``).
        mannequin: the person in the robot base frame: where the simulated user aims (its joint centres).
        cam: the calibration and clicking protocol (noise levels, number of calibration points).
        rng: noise of the calibration and the clicks.

    The calibration markers are projected with the camera's pose (seed 001's gripper-held marker, not
    rendered); the depth image is rendered once.
    """
    T_robot_cam = invert_transform(np.asarray(T_world_base, dtype=float)) @ np.asarray(camera.T_world_camera)
    K = np.asarray(camera.K, dtype=float)
    cal = calibrate(cam, rng, K=K, T_robot_camera=T_robot_cam)
    depth = camera.depth()  # float32 [m]; the only render of the trial
    true = {a: {k: np.asarray(getattr(mannequin.arms[a], k), dtype=float).copy() for k in ("wrist", "shoulder")}
            for a in ARMS}
    points = {a: {k: pick_landmark(depth, K, T_robot_cam, true[a][k], cal, cam, rng) for k in ("wrist", "shoulder")}
              for a in ARMS}
    return Landmarks(points, true, cal)

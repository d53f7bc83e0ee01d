"""A Kinect v2-like depth camera on Baxter's head, calibration to the robot, and landmark picking.

Until the shared ``dressbot.sim`` camera is connected, the depth image is ray-cast analytically against
the mannequin's capsules (the same geometry the garment mechanics use): a pixel's depth is the first
surface along its ray, so a click on the wrist returns a point on the arm's surface facing the camera,
not the joint centre — as on the real point cloud. Kinect v2 depth camera: 512 x 424 px, ~70.6 x 60 deg
field of view (fx = fy ~ 365 px), depth noise (Gaussian, sigma given in :class:`KinectParams`).

Seed 001, §3.2: the wrist and shoulder are picked by clicking on the point cloud, and the points are
mapped to the robot frame with an absolute-orientation calibration from points seen by both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import PerceptionError
from dressbot.core.transforms import invert_transform, make_transform, rot_y, transform_points
from dressbot.perception.calibration import Calibration, absolute_orientation
from dressbot.perception.point_picking import click_pixel, deproject, pick_point, project
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin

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


def render_depth(
    mannequin: Mannequin,
    cam: KinectParams,
    rng: np.random.Generator | None,
    window: tuple[int, int, int, int] | None = None,
) -> F64:
    """Depth image [m] of the mannequin's capsules (0 = no return), with depth noise if ``rng``.

    Args:
        mannequin: the scene.
        cam: camera model.
        rng: noise source (None: noise-free).
        window: ``(u0, v0, width, height)`` sub-image to render (default: the whole image).

    Returns:
        (height, width) depth of the window (pixel (u, v) of the image is ``out[v - v0, u - u0]``).
    """
    u0, v0, w, h = window if window is not None else (0, 0, cam.width, cam.height)
    T_cam_robot = invert_transform(cam.T_robot_camera())
    u, v = np.meshgrid(np.arange(u0, u0 + w) + 0.0, np.arange(v0, v0 + h) + 0.0)
    d = np.stack([(u - cam.cx_px) / cam.fx_px, (v - cam.cy_px) / cam.fy_px, np.ones_like(u)], axis=-1)
    d = d.reshape(-1, 3)
    depth = np.full(d.shape[0], np.inf)
    for a, b, r in mannequin.depth_capsules():
        a_c, b_c = transform_points(T_cam_robot, np.stack([a, b]))
        depth = np.minimum(depth, _ray_capsule(d, a_c, b_c, r))
    depth[~np.isfinite(depth)] = 0.0
    out = depth.reshape(h, w)
    if rng is not None and cam.depth_noise_m > 0:
        hit = out > 0
        out[hit] += rng.normal(0.0, cam.depth_noise_m, size=int(hit.sum()))
    return out


def _ray_capsule(d: F64, a: F64, b: F64, r: float) -> F64:
    """Depth (z) of the first hit of rays ``t * d`` (n, 3) from the origin with a capsule (inf if none)."""
    best = np.full(d.shape[0], np.inf)
    ab = b - a
    L2 = float(ab @ ab)
    if L2 > 1e-12:
        # infinite cylinder around ab, clipped to the segment
        w = ab / np.sqrt(L2)
        dp = d - (d @ w)[:, None] * w
        ap = -a - (-a @ w) * w
        A = np.einsum("ij,ij->i", dp, dp)
        B = 2.0 * dp @ ap
        C = float(ap @ ap) - r * r
        disc = B * B - 4 * A * C
        ok = (disc >= 0) & (A > 1e-12)
        t = np.where(ok, (-B - np.sqrt(np.maximum(disc, 0.0))) / (2 * np.where(A > 1e-12, A, 1.0)), np.inf)
        s = (np.where(ok, t, 0.0)[:, None] * d - a) @ w
        ok &= (t > 0) & (s >= 0) & (s <= np.sqrt(L2))
        best = np.where(ok, t, best)
    for c in (a, b):
        Bs = -2.0 * d @ c
        As = np.einsum("ij,ij->i", d, d)
        Cs = float(c @ c) - r * r
        disc = Bs * Bs - 4 * As * Cs
        t = np.where(disc >= 0, (-Bs - np.sqrt(np.maximum(disc, 0.0))) / (2 * As), np.inf)
        best = np.minimum(best, np.where(t > 0, t, np.inf))
    return best * d[:, 2]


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
    depth_clean: F64,
    K: F64,
    T_robot_camera: F64,
    p_robot_joint: F64,
    calibration: Calibration,
    cam: KinectParams,
    rng: np.random.Generator,
) -> F64:
    """Click one joint in a full noise-free depth image (H, W) of any camera; returns the robot-frame point."""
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
    uv = aim_pixel_K(_off_edges(win), K, p_cam, u0, v0)
    picked = pick_point(noisy, K, click_pixel(uv, cam.click_noise_px, rng))
    return calibration.apply(picked.p_camera)


def _off_edges(depth: F64, jump_m: float = 0.05, margin_px: int = 5) -> F64:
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


def aim_pixel_K(depth_clean: F64, K: F64, p_camera_joint: F64, u0: int = 0, v0: int = 0) -> F64:
    """:func:`aim_pixel` for an arbitrary intrinsic matrix ``K``."""
    v, u = np.nonzero(depth_clean > 0)
    if u.size == 0:
        raise PerceptionError("no surface visible around the landmark", hint="is the mannequin in view?")
    pts = deproject(K, np.c_[u + u0, v + v0], depth_clean[v, u])
    k = int(np.argmin(np.sum((pts - p_camera_joint) ** 2, axis=1)))
    return np.array([u[k] + u0, v[k] + v0], dtype=float)


class Landmarks(NamedTuple):
    """Perceived wrist and shoulder points per arm in the robot frame [m]."""

    points: dict[str, dict[str, F64]]
    true_points: dict[str, dict[str, F64]]
    calibration_rms_m: float

    def error_m(self) -> float:
        """Largest distance between a perceived landmark and the true joint centre [m]."""
        return max(float(np.linalg.norm(self.points[a][k] - self.true_points[a][k]))
                   for a in self.points for k in self.points[a])


def aim_pixel(depth_clean: F64, cam: KinectParams, p_camera_joint: F64, u0: int = 0, v0: int = 0) -> F64:
    """The pixel a user aims at for a joint: the visible surface point nearest to the joint centre.

    In a point-cloud viewer one clicks the displayed point that is on the joint, i.e. the surface
    point closest to it (a joint centre itself is inside the body and may be hidden behind a limb).
    ``depth_clean`` is a noise-free depth window whose top-left pixel is ``(u0, v0)``.
    """
    return aim_pixel_K(depth_clean, cam.K, p_camera_joint, u0, v0)


def perceive_landmarks(
    mannequin: Mannequin,
    cam: KinectParams,
    calibration: Calibration,
    rng: np.random.Generator,
    half_window_px: int = 40,
) -> Landmarks:
    """Click the wrist and shoulder of both arms in the depth image and map them to the robot frame.

    Only a window of ``2 half_window_px + 1`` pixels around each landmark is rendered (speed); the
    click, its noise and the nearest-valid-depth rule are the same as on the full image.
    """
    T_cam_robot = invert_transform(cam.T_robot_camera())
    out: dict[str, dict[str, F64]] = {}
    true: dict[str, dict[str, F64]] = {}
    hw = int(half_window_px)
    for arm in ARMS:
        g = mannequin.arms[arm]
        out[arm], true[arm] = {}, {}
        for name, p_true in (("wrist", g.wrist), ("shoulder", g.shoulder)):
            p_cam = transform_points(T_cam_robot, p_true[None, :])[0]
            uv_c, _ = project(cam.K, p_cam[None, :])
            u0 = int(np.clip(round(uv_c[0, 0]) - hw, 0, cam.width - 1))
            v0 = int(np.clip(round(uv_c[0, 1]) - hw, 0, cam.height - 1))
            w = min(2 * hw + 1, cam.width - u0)
            h = min(2 * hw + 1, cam.height - v0)
            clean = render_depth(mannequin, cam, None, (u0, v0, w, h))
            noisy = clean.copy()
            hit = noisy > 0
            if cam.depth_noise_m > 0:
                noisy[hit] += rng.normal(0.0, cam.depth_noise_m, size=int(hit.sum()))
            uv = aim_pixel(clean, cam, p_cam, u0, v0)
            click = click_pixel(uv, cam.click_noise_px, rng) - np.array([u0, v0])
            picked = pick_point(noisy, cam.K, click)
            uv_img = picked.uv_px + np.array([u0, v0])
            p_cam_picked = deproject(cam.K, uv_img, picked.depth_m)[0]
            out[arm][name] = calibration.apply(p_cam_picked)
            true[arm][name] = p_true.copy()
    return Landmarks(out, true, calibration.rms_m)

"""Glove skeleton from a colour-painted glove in RGB-D, and the image-space conditions of seed 000.

The paper paints the glove and segments it by colour (§IV-A). Each component has its own paint
(:data:`PAINT_RGB`); :func:`segment_components` thresholds hue/saturation, deprojects the pixels with the
depth image, and fits each component's skeleton: its principal axis, with the end points at the
:data:`END_PERCENTILE` and ``100 - END_PERCENTILE`` percentiles along it, moved in along the axis by
the component's radius (a painted capsule's hemispherical end cap reaches one radius beyond the end
point it is drawn from: the opening's centre, the fingertip) and from the visible surface to the axis
by the radius.

The image-space tests of §III-C are analytic on the projected hand (known pose, estimated once before
the task in the paper): a body component projects to a 2-D stadium (its axis segment with the projected
radius); the opening projects to the segment between ``xi - offset`` and ``xi + offset``; "around" is
their intersection. :func:`hand_mask` rasterises the silhouette for the planner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import PerceptionError
from dressbot.core.geometry import segment_distance
from dressbot.garments.tube import BodyCapsule
from dressbot.sim.camera import deproject, project

F64 = NDArray[np.float64]

#: paint of each glove component (0-255 RGB): root (palm), thumb, index, middle, ring, little
PAINT_RGB: dict[str, tuple[int, int, int]] = {
    "wrist": (20, 40, 230),
    "thumb": (230, 20, 20),
    "index": (230, 220, 20),
    "middle": (20, 200, 30),
    "ring": (20, 210, 220),
    "little": (220, 20, 220),
}
HUE_TOL_DEG = 18.0
MIN_SATURATION = 0.45
MIN_VALUE = 0.12
MIN_PIXELS = 6
#: painted pixels farther than this from the hand's surface are not the glove (``segment_components``) [m]
NEAR_MARGIN_M = 0.06
#: the visible extent of a component along its axis is taken between these percentiles of its points
#: (robust to a few stray pixels at the silhouette); was 3, which trimmed 2-3 mm of a 6-9 cm glove
#: finger at each end [%]
END_PERCENTILE = 1.0


@dataclass(frozen=True)
class PinholeView:
    """A calibrated camera: intrinsics K (3, 3), pose T_world_camera (4, 4) of the optical frame, size."""

    K: F64
    T_world_camera: F64
    width: int
    height: int

    def project(self, points_world: ArrayLike) -> F64:
        """(n, 3) [m] -> (n, 2) pixels."""
        return project(self.K, self.T_world_camera, np.atleast_2d(np.asarray(points_world, dtype=float))).uv

    def deproject(self, uv: ArrayLike, depth_m: ArrayLike) -> F64:
        return deproject(self.K, self.T_world_camera, uv, depth_m)

    def pixels_per_m(self, point_world: ArrayLike) -> float:
        """Image scale at ``point_world`` [px/m]."""
        p = np.asarray(point_world, dtype=float)
        T_cw = np.linalg.inv(self.T_world_camera)
        z = float((T_cw[:3, :3] @ p + T_cw[:3, 3])[2])
        return float(self.K[0, 0]) / max(z, 1e-6)


@dataclass(frozen=True)
class Stadium:
    """A body component projected to the image: axis segment (2,)+(2,) and radius [px]."""

    p0: F64
    p1: F64
    radius_px: float

    @property
    def direction(self) -> F64:
        d = self.p1 - self.p0
        n = float(np.linalg.norm(d))
        return d / n if n > 0 else np.array([1.0, 0.0])

    def intersects_segment(self, a: F64, b: F64) -> bool:
        return segment_distance(a, b, self.p0, self.p1) <= self.radius_px


def project_capsule(view: PinholeView, capsule: BodyCapsule) -> Stadium:
    uv = view.project(np.stack([capsule.base_array, capsule.tip_array]))
    mid = 0.5 * (capsule.base_array + capsule.tip_array)
    return Stadium(uv[0], uv[1], capsule.radius_m * view.pixels_per_m(mid))


def opening_segment(view: PinholeView, centre_world: ArrayLike, radius_m: float, across: F64) -> tuple[F64, F64]:
    """Projected opening: ``xi -+ offset`` with the offset along the unit image direction ``across``."""
    c = np.asarray(centre_world, dtype=float)
    xi = view.project(c)[0]
    off = radius_m * view.pixels_per_m(c) * across
    return xi - off, xi + off


def across_direction(stadium: Stadium) -> F64:
    """Unit image direction perpendicular to a projected component's axis."""
    d = stadium.direction
    return np.array([-d[1], d[0]])


def hand_mask(view: PinholeView, capsules: Sequence[BodyCapsule], margin_px: float = 0.0) -> NDArray[np.bool_]:
    """(H, W) silhouette of the given capsules (True on the hand), grown by ``margin_px``."""
    import cv2

    img = np.zeros((view.height, view.width), dtype=np.uint8)
    for cap in capsules:
        st = project_capsule(view, cap)
        r = max(1, int(round(st.radius_px + margin_px)))
        p0 = tuple(int(round(x)) for x in st.p0)
        p1 = tuple(int(round(x)) for x in st.p1)
        cv2.line(img, p0, p1, 255, thickness=2 * r + 1)
        cv2.circle(img, p0, r, 255, -1)
        cv2.circle(img, p1, r, 255, -1)
    return img > 0


@dataclass(frozen=True)
class ComponentEstimate:
    """A component's skeleton from RGB-D: base end c1, far end c2 (3,) [m] and the pixel count."""

    c1: F64
    c2: F64
    n_pixels: int


def to_hsv(rgb: NDArray[np.uint8]) -> NDArray[np.int16]:
    """OpenCV HSV (hue in degrees / 2) of an RGB image, as int16."""
    import cv2

    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV).astype(np.int16)


def paint_mask(rgb: NDArray[np.uint8], paint: tuple[int, int, int],
               hsv: NDArray[np.int16] | None = None) -> NDArray[np.bool_]:
    """Pixels whose hue is within :data:`HUE_TOL_DEG` of ``paint`` and that are saturated and lit."""
    import cv2

    hsv = to_hsv(rgb) if hsv is None else hsv
    ref = cv2.cvtColor(np.array([[paint]], dtype=np.uint8), cv2.COLOR_RGB2HSV)[0, 0].astype(np.int16)
    dh = np.abs(hsv[..., 0] - ref[0])
    dh = np.minimum(dh, 180 - dh) * 2.0  # OpenCV hue is degrees / 2
    return (dh <= HUE_TOL_DEG) & (hsv[..., 1] >= MIN_SATURATION * 255) & (hsv[..., 2] >= MIN_VALUE * 255)


def _axis_fit(points: F64, radius_m: float, camera_pos: F64) -> tuple[F64, F64]:
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    axis = vt[0]
    t = (points - centre) @ axis
    lo, hi = np.percentile(t, [END_PERCENTILE, 100.0 - END_PERCENTILE])
    # the end caps: the extreme visible points lie one radius beyond the capsule's end points (the
    # opening's centre and the tip); taking them as the ends put every opening ~one radius towards the
    # wrist, minus the trim (-6 mm median on the dev seeds' first frames; now within +-1 mm)
    if hi - lo > 2.0 * radius_m:
        lo, hi = lo + radius_m, hi - radius_m
    else:  # a short visible stub: its middle
        lo = hi = 0.5 * (lo + hi)
    e0, e1 = centre + lo * axis, centre + hi * axis
    # surface -> axis: move away from the camera by the radius
    out = []
    for e in (e0, e1):
        ray = e - camera_pos
        out.append(e + radius_m * ray / max(float(np.linalg.norm(ray)), 1e-9))
    return out[0], out[1]


def segment_components(
    rgb: NDArray[np.uint8],
    depth_m: NDArray[np.floating],
    view: PinholeView,
    radii_m: dict[str, float],
    wrist_world_m: ArrayLike,
    stride: int = 1,
    near: Sequence[BodyCapsule] = (),
    near_margin_m: float = NEAR_MARGIN_M,
    names: Sequence[str] | None = None,
) -> dict[str, ComponentEstimate]:
    """Skeletons of the painted components seen in one RGB-D frame.

    Args:
        rgb: (H, W, 3) colour image.
        depth_m: (H, W) depth [m] (0 = no return).
        view: the camera.
        radii_m: nominal radius of each component's proxy [m] (surface-to-axis correction).
        wrist_world_m: (3,) the hand's wrist (known hand pose); each component's end nearer to it is
            its base c1 (the glove is pulled on from the fingertips towards the wrist).
        stride: use every ``stride``-th pixel.
        near: the body's capsules (the known hand pose); when given, a painted pixel counts only if its
            3-D point lies within ``near_margin_m`` of one of them. The robot in view may carry a paint
            colour (Baxter's red links match the thumb's red); the glove is never far from the hand.
        near_margin_m: see ``near`` [m].
        names: segment only these components (None: all painted ones); the root must be visible only if
            it is asked for.

    Returns:
        Estimates for the components with enough pixels.

    Raises:
        PerceptionError: the root component is asked for and not visible.
    """
    rgb = np.asarray(rgb)
    depth = check_array(depth_m, "depth_m", shape=(view.height, view.width))
    if rgb.shape[:2] != depth.shape:
        raise PerceptionError(f"rgb: shape {rgb.shape} does not match depth {depth.shape}")
    cam = view.T_world_camera[:3, 3]
    raw: dict[str, tuple[F64, F64, int]] = {}
    hsv = to_hsv(rgb)
    wanted = PAINT_RGB if names is None else {n: PAINT_RGB[n] for n in names}
    for name, paint in wanted.items():
        m = paint_mask(rgb, paint, hsv) & (depth > 0)
        if stride > 1:
            sub = np.zeros_like(m)
            sub[::stride, ::stride] = m[::stride, ::stride]
            m = sub
        v, u = np.nonzero(m)
        if len(u) < MIN_PIXELS:
            continue
        pts = view.deproject(np.stack([u, v], axis=1).astype(float), depth[v, u])
        if near:
            keep = np.min([c.surface_distance_m(pts) for c in near], axis=0) <= near_margin_m
            pts = pts[keep]
            if len(pts) < MIN_PIXELS:
                continue
        e0, e1 = _axis_fit(pts, radii_m.get(name, 0.0), cam)
        raw[name] = (e0, e1, int(len(pts)))
    if "wrist" in wanted and "wrist" not in raw:
        raise PerceptionError("glove: the wrist/palm component is not visible in the image")
    ref = np.asarray(wrist_world_m, dtype=float)
    out = {}
    for name, (a, b, n) in raw.items():
        if np.linalg.norm(a - ref) > np.linalg.norm(b - ref):
            a, b = b, a
        out[name] = ComponentEstimate(a, b, n)
    return out


def angle_between_components(c1: F64, c2: F64, b1: F64, b2: F64) -> float:
    """Angle between garment (c1 -> c2) and body (b1 -> b2) components [rad]."""
    u, v = c2 - c1, b2 - b1
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu == 0 or nv == 0:
        return 0.0
    return math.acos(max(-1.0, min(1.0, float(u @ v) / (nu * nv))))

"""One garment tube opening on one body capsule: the shared reduced-order mechanics.

Notation (``../shared/GARMENTS.md``, seed 000 ``l_i = <c_i1, c_i2, b_i1, b_i2>``):

* body capsule j from base ``b_j1`` to tip ``b_j2`` with radius ``rho_j`` [m]; unit axis ``a_j`` points
  from the tip to the base (the direction of pulling a garment on);
* the opening's insertion depth ``s`` [m] is measured from the tip along ``a_j`` (``s = 0`` at the tip,
  ``s = l_j`` at the base, the goal of pulling);
* the opening ring is held by a gripper at ``g``; the garment between the ring and the grasp stretches
  with axial stiffness ``k_a`` [N/m], so the force on the gripper is ``-k_a * (g - c)`` with ``c`` the
  ring centre on the axis.

Quasi-static sliding: the ring advances when the axial pull ``k_a (s_g - s)`` exceeds the required force
``F_req = mu N e^{mu theta} + F_extra`` (capstan amplification by the misalignment angle ``theta``) and
then sits where the pull equals ``F_req``; otherwise it sticks and the gripper force keeps rising while the
robot moves on, which is what the papers' force thresholds detect.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule, cross3, vector_norm

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class TubeParams:
    """Mechanical parameters of one garment tube (all SI).

    Attributes:
        rest_radius_m: unstretched radius of the tube/opening r_i [m].
        rest_length_m: unstretched length L_i [m]; also the lever for the fold angle.
        hoop_stiffness_n_per_m2: k_h, hoop tension per unit length per metre of radial stretch [N/m^2].
        axial_stiffness_n_per_m: k_a, stretch stiffness between the ring and the grasped point [N/m].
        friction_coefficient: Coulomb mu between fabric and the body surface [-].
        lateral_stiffness_n_per_m: stiffness of the garment against lateral (off-axis) displacement [N/m].
    """

    rest_radius_m: float
    rest_length_m: float
    hoop_stiffness_n_per_m2: float
    axial_stiffness_n_per_m: float
    friction_coefficient: float
    lateral_stiffness_n_per_m: float = 100.0

    def validate(self) -> None:
        for name in ("rest_radius_m", "rest_length_m", "axial_stiffness_n_per_m"):
            if not getattr(self, name) > 0:
                raise InputError(f"TubeParams.{name}: expected > 0, got {getattr(self, name)!r}")
        if self.hoop_stiffness_n_per_m2 < 0 or self.friction_coefficient < 0 or self.lateral_stiffness_n_per_m < 0:
            raise InputError("TubeParams: stiffnesses and friction must be >= 0")


def capstan_factor(friction_coefficient: float, angle_rad: float) -> float:
    """Capstan amplification ``e^{mu theta}`` for a misalignment angle theta [rad] (theta >= 0)."""
    return math.exp(friction_coefficient * max(0.0, angle_rad))


def fit_normal_force(params: TubeParams, body_radius_m: float, contact_length_m: float) -> float:
    """Normal force N [N] of a stretched tube on a body component.

    ``T = k_h (rho - r)`` hoop tension per unit length; ``N = 2 pi T lambda`` over contact length
    ``lambda = min(s, L)``. A tube looser than the body (``r >= rho``) presses with no force.
    """
    stretch = max(0.0, body_radius_m - params.rest_radius_m)
    lam = max(0.0, min(contact_length_m, params.rest_length_m))
    return 2.0 * math.pi * params.hoop_stiffness_n_per_m2 * stretch * lam


class CapsuleProjection(NamedTuple):
    """A point expressed relative to a capsule: depth along the axis from the tip [m] and lateral offset."""

    depth_m: float
    lateral: F64  # (3,) offset from the axis [m], perpendicular to it


def project_on_capsule(point: ArrayLike, capsule: BodyCapsule) -> CapsuleProjection:
    """Depth ``s`` of ``point`` along ``capsule`` (from the tip, unclamped) and its lateral offset (3,)."""
    p = np.asarray(point, dtype=float)
    a = capsule.axis
    rel = p - capsule.tip_array
    s = float(rel @ a)
    return CapsuleProjection(s, rel - s * a)


class SlideResult(NamedTuple):
    """Outcome of one quasi-static update of an opening held by a gripper."""

    depth_m: float  # new insertion depth s in [0, l_j] (or < 0 when it slid off the tip)
    force_on_gripper_n: F64  # (3,) force the garment applies to the gripper, world frame [N]
    angle_rad: float  # misalignment angle between the pull and the body axis [rad]
    required_force_n: float  # axial force needed to slide, F_req [N]
    sliding: bool  # True if the opening moved this update
    slid_off: bool  # True if the opening left the capsule over the tip


def slide_opening(
    params: TubeParams,
    capsule: BodyCapsule,
    depth_m: float,
    grasp_point: ArrayLike,
    extra_resistance_n: float = 0.0,
    fold_angle_rad: float = 0.0,
    grasp_offset_m: float = 0.0,
) -> SlideResult:
    """Advance (or hold) an opening around ``capsule`` given where the gripper holds it.

    Args:
        params: the tube's mechanics.
        capsule: body component the opening is around.
        depth_m: current insertion depth s [m].
        grasp_point: (3,) gripper grasp point, world frame [m].
        extra_resistance_n: additional axial resistance [N] (topology blocking, knuckles, ...).
        fold_angle_rad: extra misalignment from an existing fold of the tube [rad].
        grasp_offset_m: rest axial distance between ring and grasp (0: the gripper holds the ring) [m].

    Returns:
        SlideResult with the new depth, the force on the gripper and the sliding state.

    Friction always opposes the relative motion: a pull towards the base can only increase ``s`` and a
    push/pull towards the tip can only decrease it (the tube buckles under compression, so a push only
    transmits friction-limited force).
    """
    g = np.asarray(grasp_point, dtype=float)
    a = capsule.axis
    proj = project_on_capsule(g, capsule)
    s_g = proj.depth_m - grasp_offset_m  # where the ring would sit with no stretch
    lateral = proj.lateral
    d_lat = vector_norm(lateral)
    contact = max(0.0, min(depth_m, capsule.length_m))
    n_fit = fit_normal_force(params, capsule.radius_m, contact)
    theta = math.atan2(d_lat, params.rest_length_m) + max(0.0, fold_angle_rad)
    f_req = params.friction_coefficient * n_fit * capstan_factor(params.friction_coefficient, theta)
    f_req += max(0.0, extra_resistance_n)
    k_a = params.axial_stiffness_n_per_m
    e = s_g - depth_m  # axial stretch (> 0: pulling towards the base)
    new_depth = depth_m
    sliding = False
    if e > 0.0 and k_a * e > f_req:
        new_depth = s_g - f_req / k_a
        sliding = True
    elif e < 0.0:
        # compression: the tube buckles; it transmits at most friction-limited force towards the tip
        if k_a * (-e) > f_req:
            new_depth = s_g + f_req / k_a
            sliding = True
    length = capsule.length_m
    if new_depth > length:
        new_depth = length
    slid_off = new_depth < 0.0
    e_new = s_g - new_depth
    axial_force = k_a * e_new if e_new > 0 else max(k_a * e_new, -f_req)
    # force on the gripper: the garment pulls the gripper back towards the ring (against the pull)
    force = -axial_force * a - params.lateral_stiffness_n_per_m * lateral
    return SlideResult(float(new_depth), force, float(theta), float(f_req), sliding, bool(slid_off))


#: samples of the ring's projected ellipse in :func:`ring_clears_capsule` (distance error below
#: ``a (pi / n)^2 / 2``: 1e-4 mm for a 10 mm ring)
ELLIPSE_SAMPLES = 720


@functools.lru_cache(maxsize=1)
def _ellipse_angles() -> tuple[F64, F64]:
    """cos and sin (read-only) of the :data:`ELLIPSE_SAMPLES` angles at which
    :func:`ring_clears_capsule` samples the ellipse, computed once (the same arrays every call)."""
    t = np.linspace(0.0, 2.0 * math.pi, ELLIPSE_SAMPLES, endpoint=False)
    cos_t, sin_t = np.cos(t), np.sin(t)
    cos_t.flags.writeable = sin_t.flags.writeable = False
    return cos_t, sin_t


def ring_clears_capsule(
    ring_centre: ArrayLike,
    ring_normal: ArrayLike,
    ring_radius_m: float,
    capsule: BodyCapsule,
    compliance_m: float = 0.0,
) -> bool:
    """Whether a ring moved along ``capsule``'s axis passes over it without touching it (exact geometry).

    The opening is a rigid circle of radius ``ring_radius_m + compliance_m`` (``compliance_m``: the
    radial stretch the fabric opening gives without resisting, see ``GloveParams.opening_compliance_m``).
    Projected onto the capsule's cross-section plane, a circle of radius R tilted by ``a`` from
    perpendicular is an ellipse with semi-axes R and R cos a; it passes a capsule of radius rho iff the
    capsule's cross-section (a disk of radius rho around the axis) lies inside that ellipse: the axis
    inside it and at least rho from its boundary. Untilted, that is the centre within ``R - rho`` of
    the axis (a rigid ring of radius r passes only within ``r - rho``, not ``r``).
    """
    c = np.asarray(ring_centre, dtype=float)
    n = np.asarray(ring_normal, dtype=float)
    n = n / vector_norm(n)
    a = capsule.axis
    big = float(ring_radius_m) + max(0.0, float(compliance_m))
    rho = capsule.radius_m
    if big <= rho:
        return False
    cos_tilt = abs(float(n @ a))
    # ellipse axes in the cross-section plane: u (major, the ring's diameter perpendicular to the axis)
    u = cross3(n, a)
    if vector_norm(u) < 1e-12:  # untilted: every in-plane direction is a major axis
        u = cross3(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    u = u / vector_norm(u)
    w = cross3(a, u)
    A, B = big, big * cos_tilt
    if B <= rho:
        return False
    lat = project_on_capsule(c, capsule).lateral
    # the axis relative to the ellipse centre, in its (u, w) frame
    px, py = -float(lat @ u), -float(lat @ w)
    if (px / A) ** 2 + (py / B) ** 2 >= 1.0:
        return False
    cos_t, sin_t = _ellipse_angles()
    d2 = (A * cos_t - px) ** 2 + (B * sin_t - py) ** 2
    return bool(float(d2.min()) >= rho * rho)


def ring_enters_tip(
    ring_centre: ArrayLike,
    ring_normal: ArrayLike,
    ring_radius_m: float,
    capsule: BodyCapsule,
    compliance_m: float = 0.0,
) -> bool:
    """True when a ring placed at the tip region can pass over the tip b_j2 (base-to-tip entry).

    Its depth must lie within the first ring radius beyond the tip, and the ring, stretched by
    ``compliance_m``, must clear the capsule (:func:`ring_clears_capsule`: centre within
    ``r + compliance - rho`` of the axis when untilted; a tilt shrinks the projected opening to
    ``(r + compliance) cos a`` across). Before issue 12 the rule accepted centres within ``r`` of the
    axis and any tilt up to a fixed limit.
    """
    proj = project_on_capsule(np.asarray(ring_centre, dtype=float), capsule)
    if proj.depth_m < -ring_radius_m or proj.depth_m > capsule.length_m:
        return False
    return ring_clears_capsule(ring_centre, ring_normal, ring_radius_m, capsule, compliance_m)


#: what an opening pulled onto a fingertip does (:func:`opening_at_tip`)
TipOutcome = Literal["entered", "caught", "slid_off"]


def opening_at_tip(
    ring_centre: ArrayLike,
    ring_normal: ArrayLike,
    ring_radius_m: float,
    capsule: BodyCapsule,
    compliance_m: float = 0.0,
    catch_band_m: float = 0.0,
) -> TipOutcome:
    """What an opening pulled onto ``capsule``'s tip does: passes over it, catches its rim on it, or is
    pushed aside by it and slides past beside the finger.

    * ``"entered"``: the ring, stretched by ``compliance_m``, clears the capsule (:func:`ring_clears_capsule`);
    * ``"caught"``: it does not, but would clear with ``catch_band_m`` more: the rounded tip meets the rim
      on its flank, pushing it outwards, and the tension of the free rim (pulled back towards the grasp
      line) holds it there -- the rim sits on the tip;
    * ``"slid_off"``: farther off axis the tip meets the rim near its apex; the rim's tension pulls it off
      the tip's far side and the fabric slides past beside the finger (a rigid ring would catch there
      until its centre is ``r + rho`` off the axis; the flex cloth of ``docs/cloth.md`` never does).

    Untilted, the bands are the centre within ``r + c - rho`` (entered), within ``r + c + b - rho``
    (caught) and beyond (slid off); a tilt narrows both through the projected ellipse. ``catch_band_m``
    is ``GloveParams.opening_catch_band_m``, fitted to flex runs (``dressbot garments calibrate``).
    """
    if ring_clears_capsule(ring_centre, ring_normal, ring_radius_m, capsule, compliance_m):
        return "entered"
    band = max(0.0, float(catch_band_m))
    if band > 0.0 and ring_clears_capsule(ring_centre, ring_normal, ring_radius_m, capsule,
                                          max(0.0, float(compliance_m)) + band):
        return "caught"
    return "slid_off"

"""A MuJoCo flex T-shirt sleeve with its armhole, pulled over an arm: the cloth reference of ``ArmholeModel``.

The reduced-order T-shirt (``garments.tshirt``) slides a rigid ring along the arm's capsule chain by rules.
Here the armhole is the rim of a cloth tube (the sleeve) built with the glove finger's machinery
(:func:`~dressbot.garments.flex.tube.flex_tube_mjcf`, the same stepping loop and divergence checks): the
grippers hold the rim at two grasp patches, the sleeve trails from it away from the body (the way a sleeve
hangs from an armhole that is put on hand first), gravity is on, and the arm is the chain of
:class:`~dressbot.core.geometry.BodyCapsule` the caller passes (hand, forearm, upper arm; fingertips first).

Frames: world = the frame of the capsules (for seed 001 the robot base frame, z up). The tube frame has
its z axis along the sleeve (``-a``, with ``a`` the hand capsule's tip-to-base axis: the sleeve points away
from the shoulder), its y axis the world up direction projected on the armhole plane; the armhole lies in
the plane normal to ``a`` (the gripper approach axis of seed 001's taught path), its centre ``hang_m``
below the grasp point like ``garments.tshirt.ring_frame``.

Geometry and material come from the reduced-order model (:meth:`FlexSleeve.from_tshirt`): armhole radius
``TShirtParams.armhole_radius_m``, sleeve length ``2 hang_m`` (the fabric tube the reduced-order armhole
slides with, ``ArmholeModel._tube.rest_length_m``), friction ``TShirtParams.friction_coefficient``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.flex.tube import FlexMaterial, FlexTube, _Experiment, _winds_around_axis, flex_tube_mjcf

F64 = NDArray[np.float64]
SleeveOutcome = Literal["on_arm", "stuck_on_hand", "stuck_on_elbow", "slid_off", "diverged"]
#: how far an ``on_arm`` sleeve got, by the depth of its rim along the chain (``docs/cloth.md``)
Depth = Literal["on_hand", "past_hand", "past_elbow", "at_shoulder", ""]
GRAVITY_M_S2 = 9.81

#: cotton jersey (T-shirt knit), 0.15-0.25 kg/m^2 as sold; 0.18 kg/m^2 (a common 180 g/m^2 T-shirt jersey) is
#: our choice in that range. Thickness 1 mm: jersey is 0.5-1 mm; our choice at the upper end (the vertex
#: spheres are the collision thickness). Stretch and contact time constants: the glove's (docs/cloth.md).
JERSEY = FlexMaterial(mass_per_area_kg_m2=0.18, thickness_m=0.001)


@dataclass(frozen=True)
class FlexSleeve:
    """Geometry and resolution of the sleeve.

    Attributes:
        armhole_radius_m: rest radius of the armhole and the sleeve tube [m].
        length_m: sleeve length [m].
        hang_m: distance of the armhole centre below the grasp point (the mocap gripper body) [m].
        n_around: vertices around each ring (even).
        n_along: rings along the sleeve (the armhole is ring 0).
        grasp_angle_deg: the two grasp points sit on the rim this far either side of its top [deg] (the
            nearest rim vertices are held). None: ``acos(hang_m / armhole_radius_m)``, where the rim is
            ``hang_m`` above the centre, i.e. the gripper pinches the armhole's top edge as the reduced-order
            model assumes (21 deg for the default shirt: the two points 5.4 cm apart).
        grasp_patch: rim vertices on each side of a grasp point that are held too.
    """

    armhole_radius_m: float = 0.075
    length_m: float = 0.14
    hang_m: float = 0.07
    n_around: int = 12
    n_along: int = 5
    grasp_angle_deg: float | None = None
    grasp_patch: int = 0

    def __post_init__(self) -> None:
        self.tube()  # validates radius, length and resolution
        if not (0.0 < self.grasp_angle < 180.0 and self.hang_m >= 0.0):
            raise InputError(f"FlexSleeve.grasp_angle_deg: expected 0-180, got {self.grasp_angle_deg}")
        if len(set(self.grasp_vertices())) < 2:
            raise InputError(f"FlexSleeve: the grasp points fall on one vertex at n_around={self.n_around}")

    @property
    def grasp_angle(self) -> float:
        """The grasp points' angle from the top of the rim [deg] (see ``grasp_angle_deg``)."""
        if self.grasp_angle_deg is not None:
            return self.grasp_angle_deg
        # where the rim is hang_m above the centre; a hang of a radius or more (the T-shirt's shoulder strap,
        # 0.10 m over a 0.075 m armhole) puts the grasp above the rim: the two vertices beside the top
        if self.hang_m >= self.armhole_radius_m:
            return 360.0 / self.n_around
        return math.degrees(math.acos(self.hang_m / self.armhole_radius_m))

    @classmethod
    def from_tshirt(cls, armhole_radius_m: float, hang_m: float, **resolution: int) -> FlexSleeve:
        """The sleeve of a ``TShirtParams``: its armhole radius, a length of ``2 hang_m``, its hang."""
        return cls(armhole_radius_m=armhole_radius_m, length_m=2.0 * max(hang_m, 1e-3), hang_m=hang_m, **resolution)

    def tube(self) -> FlexTube:
        return FlexTube(radius_m=self.armhole_radius_m, length_m=self.length_m, n_around=self.n_around,
                        n_along=self.n_along, grasp_patch=self.grasp_patch)

    def grasp_vertices(self) -> NDArray[np.int64]:
        """Rim vertices the grippers hold: the vertices nearest to ``grasp_angle`` either side of the top (local
        +y), and ``grasp_patch`` neighbours each side of them."""
        n, k = self.n_around, self.grasp_patch
        step = 360.0 / n
        centres = [int(round((90.0 + s * self.grasp_angle) / step)) % n for s in (-1.0, 1.0)]
        return np.array(sorted({(c + o) % n for c in centres for o in range(-k, k + 1)}), dtype=np.int64)


@dataclass
class SleeveRun:
    """What one flex sleeve pull measured."""

    outcome: SleeveOutcome
    depth: Depth
    #: mean depth of the free rim along the arm chain from the fingertips at the end [m]
    rim_depth_m: float
    #: depth of the armhole centre the grippers carry (their path) at the end [m]
    gripper_depth_m: float
    #: 95th percentile of the grasp force magnitude over the pull [N]
    grasp_force_p95_n: float
    steps: int
    wall_s: float
    sim_s: float
    detail: str = ""
    #: sample times [s] (from the start of the pull; the settling before it is left out)
    t_s: list[float] = field(default_factory=list)
    #: grasp force on the grippers, world frame [N], per sample
    grasp_force_n: list[tuple[float, float, float]] = field(default_factory=list)
    #: free-rim depth along the chain per sample [m]
    rim_depth_trace_m: list[float] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("inf")


def chain_depth(point: F64, chain: tuple[BodyCapsule, ...]) -> tuple[float, int]:
    """Depth [m] along the chain from the fingertips of the point of the chain's axis nearest to ``point``,
    and the index of that capsule (0 hand)."""
    best = (math.inf, 0.0, 0)
    offset = 0.0
    for k, c in enumerate(chain):
        s = float(np.clip((point - c.tip_array) @ c.axis, 0.0, c.length_m))
        lat = float(np.linalg.norm(point - c.point_at_depth(s)))
        # the first segment is unclamped before its tip (a rim in front of the fingertips has a negative depth)
        if k == 0:
            s = min(float((point - c.tip_array) @ c.axis), c.length_m)
        if lat < best[0] - 1e-12:
            best = (lat, offset + s, k)
        offset += c.length_m
    return best[1], best[2]


def depth_class(depth_m: float, chain: tuple[BodyCapsule, ...]) -> Depth:
    """``on_hand`` / ``past_hand`` (beyond the wrist) / ``past_elbow`` / ``at_shoulder`` (past the elbow by at
    least half the upper arm: seed 001's "reaches up to shoulder nearly", as docs/tshirt.md defines success)."""
    lengths = [c.length_m for c in chain]
    hand, elbow = lengths[0], lengths[0] + lengths[1]
    if depth_m >= elbow + 0.5 * lengths[2]:
        return "at_shoulder"
    if depth_m >= elbow:
        return "past_elbow"
    return "past_hand" if depth_m >= hand else "on_hand"


def chain_path(chain: tuple[BodyCapsule, ...], start_depth_m: float, end_depth_m: float) -> list[tuple[F64, float]]:
    """The chain's axis from ``start_depth_m`` to ``end_depth_m`` (depths from the fingertips, a negative start
    before them) as straight moves: (unit direction (3,), length [m]) per capsule it crosses."""
    out: list[tuple[F64, float]] = []
    offset = 0.0
    for k, c in enumerate(chain):
        lo = -math.inf if k == 0 else offset
        hi = offset + c.length_m if k < len(chain) - 1 else math.inf
        seg = min(end_depth_m, hi) - max(start_depth_m, lo)
        if seg > 1e-9:
            out.append((c.axis, seg))
        offset += c.length_m
    return out


def chain_point(chain: tuple[BodyCapsule, ...], depth_m: float) -> F64:
    """The point (3,) of the chain's axis at ``depth_m`` from the fingertips (the hand's axis extended before
    them, the last capsule's beyond its base), following the same moves as :func:`chain_path`."""
    p = chain[0].tip_array + min(depth_m, 0.0) * chain[0].axis
    for direction, length in chain_path(chain, 0.0, depth_m):
        p = p + length * direction
    return p


def path_side(axis: F64) -> F64:
    """Horizontal unit vector (3,) normal to ``axis``: the direction of a sideways path error."""
    side = np.cross(np.array([0.0, 0.0, 1.0]), axis)
    n = float(np.linalg.norm(side))
    return side / n if n > 1e-9 else np.array([0.0, 1.0, 0.0])


def _frame(axis: F64) -> tuple[F64, F64]:
    """Rotation (3, 3) of the sleeve frame (z = -axis, y = world up in the armhole plane) and its quaternion."""
    z = -axis / np.linalg.norm(axis)
    up = np.array([0.0, 0.0, 1.0])
    y = up - (up @ z) * z
    if np.linalg.norm(y) < 1e-9:  # an arm pointing straight up or down: any y in the plane
        y = np.array([1.0, 0.0, 0.0]) - z[0] * z
    y /= np.linalg.norm(y)
    R = np.column_stack([np.cross(y, z), y, z])
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, R.ravel())
    return R, q


def pull_sleeve_over_arm(chain: tuple[BodyCapsule, ...], start_depth_m: float, end_depth_m: float,
                         sleeve: FlexSleeve | None = None, material: FlexMaterial = JERSEY, skin_friction: float = 0.45,
                         speed_m_s: float = 0.1, settle_s: float = 0.3, hold_s: float = 0.2,
                         timestep_s: float = 0.002, sample_every: int = 10, stuck_lag_m: float = 0.1,
                         gravity: bool = True, approach_axis: F64 | None = None, lateral_m: float = 0.0,
                         follow_chain: bool = False) -> SleeveRun:
    """Pull the sleeve's armhole along ``chain`` (hand, forearm, upper arm) from ``start_depth_m`` (negative:
    beyond the fingertips) to ``end_depth_m`` along the hand axis, in a straight line at ``speed_m_s``.
    The armhole plane is normal to the grippers' ``approach_axis`` (3,) (default: the hand axis; seed 001
    keeps the taught orientation, so on an inclined arm the armhole starts tilted to it). The path is
    displaced ``lateral_m`` sideways (:func:`path_side`) from the hand axis (an error of the planned path).

    The armhole starts centred on the hand axis (the grasp point ``hang_m`` above it), the cloth settles
    under gravity for ``settle_s`` with the grippers still, then the grippers move and hold ``hold_s`` at
    the end. Outcome at the end, from the free rim (the rim vertices the grippers do not hold):
    ``"diverged"`` (NaN or an over-stretched edge; the run stops), else, if the free rim lags the grippers'
    armhole centre by more than ``stuck_lag_m`` along the chain, ``"stuck_on_hand"`` (rim on the hand) or
    ``"stuck_on_elbow"`` (rim beyond the wrist); else ``"on_arm"`` if the rim winds around the arm at its
    depth, with :func:`depth_class`; else ``"slid_off"``.

    ``follow_chain``: the armhole centre follows the chain's axis instead of the hand axis (one straight
    move per capsule, at ``speed_m_s``; :func:`chain_path`): a bent arm (the jacket user's elbow) is
    followed to the shoulder. The grippers keep their orientation.
    """
    if len(chain) != 3:
        raise InputError(f"pull_sleeve_over_arm: chain must be (hand, forearm, upper arm), got {len(chain)} capsules")
    if not (math.isfinite(start_depth_m) and math.isfinite(end_depth_m) and end_depth_m > start_depth_m):
        raise InputError(f"pull_sleeve_over_arm: need finite start < end depth, got {start_depth_m}, {end_depth_m}")
    if not speed_m_s > 0:
        raise InputError(f"pull_sleeve_over_arm: speed_m_s must be > 0, got {speed_m_s}")
    sleeve = sleeve or FlexSleeve()
    tube = sleeve.tube()
    hand = chain[0]
    a = hand.axis
    R, q = _frame(a if approach_axis is None else np.asarray(approach_axis, dtype=float))
    up = R[:, 1]
    centre0 = hand.point_at_depth(start_depth_m) + lateral_m * path_side(a)
    grip0 = centre0 + sleeve.hang_m * up
    g = (0.0, 0.0, -GRAVITY_M_S2) if gravity else (0.0, 0.0, 0.0)
    xml = flex_tube_mjcf(tube, material, chain, skin_friction, centre0, q, sleeve.grasp_vertices(), grip0,
                         timestep_s, g, "flex_sleeve_over_arm")
    ex = _Experiment(xml, tube, tuple(c.name for c in chain))
    _, _, detail, wall0 = ex.run(np.zeros(3), 0.0, settle_s, sample_every)
    free = np.setdiff1d(tube.rim(), sleeve.grasp_vertices())
    rim_trace: list[float] = []

    def rim_depth(d: mujoco.MjData) -> float:
        return chain_depth(np.asarray(d.flexvert_xpos[free]).mean(axis=0), chain)[0]

    pull_s = (end_depth_m - start_depth_m) / speed_m_s
    forces: list[tuple[float, float, float]] = []
    times: list[float] = []
    wall = 0.0
    settle_sim = ex.data.time
    moves = (chain_path(chain, start_depth_m, end_depth_m) if follow_chain
             else [(a, end_depth_m - start_depth_m)])
    pull_sim = 0.0
    for k, (direction, length) in enumerate(moves):
        if detail:
            break
        ex.p0 = ex.data.mocap_pos[0].copy()
        ex.data.time = 0.0  # this move's clock (the mocap path is a function of data.time)
        hold = hold_s if k == len(moves) - 1 else 0.0
        _, t_k, detail, w_k = ex.run(speed_m_s * direction, length / speed_m_s, hold, sample_every,
                                     on_sample=lambda d: rim_trace.append(rim_depth(d)))
        times += [pull_sim + t for t in t_k]
        forces += [(float(f[0]), float(f[1]), float(f[2])) for f in ex.grasp_n]
        wall += w_k
        pull_sim += ex.data.time
    sim_s = settle_sim + pull_sim
    steps = int(round(sim_s / timestep_s))
    p95 = float(np.percentile([np.linalg.norm(f) for f in forces], 95)) if forces else 0.0
    grip_depth = start_depth_m + speed_m_s * min(pull_sim, pull_s)
    if detail:
        return SleeveRun("diverged", "", float("nan"), grip_depth, p95, steps, wall0 + wall, sim_s, detail,
                         times, forces, rim_trace)
    pos = np.asarray(ex.data.flexvert_xpos)
    depth, k = chain_depth(pos[free].mean(axis=0), chain)
    outcome: SleeveOutcome
    dclass: Depth = ""
    if grip_depth - depth > stuck_lag_m:
        outcome = "stuck_on_hand" if depth < hand.length_m else "stuck_on_elbow"
    else:
        cap = chain[k]
        s = float(np.mean(np.clip((pos[tube.rim()] - cap.tip_array) @ cap.axis, 0.0, cap.length_m)))
        rel = pos[tube.rim()] - cap.point_at_depth(s)
        Rc, _ = _frame(cap.axis)
        if _winds_around_axis(np.column_stack([rel @ Rc[:, 0], rel @ Rc[:, 1]])) and depth > 0.0:
            outcome, dclass = "on_arm", depth_class(depth, chain)
        else:
            outcome = "slid_off"
    return SleeveRun(outcome, dclass, depth, grip_depth, p95, steps, wall0 + wall, sim_s, "", times, forces,
                     rim_trace)


__all__ = ["JERSEY", "FlexSleeve", "SleeveRun", "chain_depth", "chain_path", "chain_point", "depth_class", "path_side",
           "pull_sleeve_over_arm"]

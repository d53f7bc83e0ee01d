"""Sleeveless T-shirt: two armholes held open by the grippers, sliding hand -> forearm -> upper arm.

Reduced-order, quasi-static mechanics built on :mod:`dressbot.garments.tube` (``../shared/GARMENTS.md``).
Each armhole is a loose ring of radius ``r`` held at its top edge by one gripper; the fabric hangs, so
the ring centre lies ``hang_m`` below the grasp point, in the ring plane whose normal is the gripper's
approach axis. For a limb of radius ``rho`` passing through a ring tilted by ``beta`` from
perpendicular, the free clearance is ``r cos(beta) - rho``.

Topology (explicit state, changed only by events):

* ``approach``: the ring has not reached the fingertips. When its centre crosses the fingertip plane
  with lateral offset ``d`` from the hand axis, the ring
  - *enters* if ``d <= r cos(beta) - rho_hand + entry_compliance_m`` (the rounded fingertips deflect
    the rim by up to the compliance),
  - *misses* the arm if ``d >= r cos(beta) + rho_hand`` (the hand passes outside the opening; Fig. 8
    "sleeve ... entirely missing"),
  - otherwise *catches on the fingers* (Fig. 8): the rim rests on the fingertips, the fabric between
    rim and gripper stretches with ``k_a`` while the robot moves on, and its pull ``F`` widens the knit
    opening, ``r_eff = r + F / k_rim``; the rim slips over the fingertips into the opening (``on_arm``)
    once ``d <= r_eff cos(beta) - rho_hand + entry_compliance_m`` (or when the gripper brings the ring back
    within the clearance), unless the pull first exceeds what the pinch holds.
* ``on_arm``: the ring is around the chain at depth ``s`` from the fingertips. Where the gripper's ring
  centre is further from the limb axis than the clearance, the rim is pressed on the limb with
  ``N = k_lat * excess``; with the garment's weight draped on the arm (``N_w``), sliding needs
  ``F_req = mu (N + N_w) e^{mu theta}`` (capstan, ``theta = atan(excess / L) + beta``) and
  :func:`~dressbot.garments.tube.slide_opening` advances or sticks the ring; sticking while the robot
  moves on stretches the garment and raises the gripper force: "stuck on the arm" (Fig. 8).
* ``dropped``: the force exceeded what the gripper's pinch holds; the garment slipped out.

The force on each gripper (world frame) is returned so a wrench estimate can see it.

The shirt body between the two armholes (:func:`body_tension`, issue 12) is a tension-only element between
the two grasped edges through the neck opening: it pulls each gripper towards the other and moves each
ring in its plane by ``pull / k_lat``, so the two arms interact.

:class:`TShirtGarment` is the whole shirt as the world steps it (the ``GarmentCoupling`` of
:mod:`dressbot.sim.interfaces`): one :class:`ArmholeModel` per gripper, advanced after every world step
from that gripper's pose, its force applied to the gripper during the next step. A task changes it only
by moving and closing grippers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_positive
from dressbot.core.errors import InputError
from dressbot.core.geometry import vector_norm
from dressbot.garments.tube import BodyCapsule, TubeParams, capstan_factor, project_on_capsule, slide_opening

F64 = NDArray[np.float64]

ArmholeState = Literal["approach", "on_arm", "caught_fingers", "missed", "dropped"]
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class TShirtParams:
    """Mechanical parameters of the sleeveless T-shirt (SI units; sources in docs/tshirt.md).

    Attributes:
        armhole_radius_m: r, radius of the open armhole (~0.47 m armhole girth of an adult M shirt) [m].
        hang_m: distance of the ring centre below the grasp point [m] (the gripper holds the shoulder strap,
            ~2.5 cm above the armhole's top edge: r + 2.5 cm; so that Baxter's wrist clears the forearm).
        mass_kg: garment mass (thin knit sleeveless shirt ~0.12 kg) [kg]; half hangs on each gripper.
        friction_coefficient: mu, knit fabric on the mannequin's soft skin [-] (a trial's garment samples it
            from ``[friction_min, friction_max]``, :func:`sample_tshirt_params`).
        friction_min: lower end of the per-trial mu distribution [-] (GARMENTS.md: 0.3).
        friction_max: upper end of the per-trial mu distribution [-] (GARMENTS.md: 0.6); equal to
            ``friction_min`` fixes mu (the friction rows of the sensitivity table, docs/tshirt.md).
        axial_stiffness_n_per_m: k_a, stretch between the grasped edge and the rim in contact [N/m].
        lateral_stiffness_n_per_m: k_lat, resistance of the rim pressed across a limb [N/m].
        entry_compliance_m: how far the rounded fingertips can deflect the rim into the opening [m].
        shoulder_stop_m: the ring stops this far before the shoulder joint (axilla / shirt body) [m].
        hold_force_n: force at which the garment slips out of a Baxter parallel gripper's pinch [N].
        engagement_margin_m: a ring crossing the fingertip plane farther than ``r + rho_hand`` plus this
            from the hand axis passes beside the hand without touching it (stays in ``approach``) [m].
        rim_stretch_stiffness_n_per_m: k_rim, how the opening's radius grows with the pull on a rim caught
            on the fingertips, ``r_eff = r + F / k_rim`` (knit armhole band) [N/m].
        body_rest_width_m: L_b, grasp-to-grasp length of the shirt between the two armholes (shoulder seams
            and the neck opening pulled flat) below which the shirt body is slack [m].
        body_stiffness_n_per_m: k_b, stretch stiffness of the shirt body between the grasped edges
            (front/back panels and neckband in series) [N/m].
    """

    armhole_radius_m: float = 0.075
    hang_m: float = 0.10
    mass_kg: float = 0.12
    friction_coefficient: float = 0.45
    axial_stiffness_n_per_m: float = 150.0
    lateral_stiffness_n_per_m: float = 150.0
    entry_compliance_m: float = 0.01
    shoulder_stop_m: float = 0.04
    hold_force_n: float = 30.0
    engagement_margin_m: float = 0.05
    rim_stretch_stiffness_n_per_m: float = 500.0
    body_rest_width_m: float = 0.50
    body_stiffness_n_per_m: float = 20.0
    friction_min: float = 0.3
    friction_max: float = 0.6

    def validate(self) -> None:
        for name in ("armhole_radius_m", "axial_stiffness_n_per_m", "hold_force_n", "rim_stretch_stiffness_n_per_m",
                     "body_rest_width_m"):
            check_positive(getattr(self, name), f"TShirtParams.{name}")
        for name in ("hang_m", "mass_kg", "friction_coefficient", "lateral_stiffness_n_per_m",
                     "entry_compliance_m", "shoulder_stop_m", "body_stiffness_n_per_m"):
            check_positive(getattr(self, name), f"TShirtParams.{name}", strict=False)
        check_positive(self.friction_min, "TShirtParams.friction_min", strict=False)
        if self.friction_max < self.friction_min:
            raise InputError(f"TShirtParams.friction_max {self.friction_max} < friction_min {self.friction_min}")


@dataclass
class Armhole:
    """State of one armhole.

    Attributes:
        state: topology state (see the module docstring).
        depth_m: insertion depth along the chain from the fingertips [m] (on_arm).
        segment: index into the arm chain (0 hand, 1 forearm, 2 upper arm).
        event_time_s: when the state last changed [s] (None before any change).
        stuck_since_s: start of the current sticking while the gripper advances [s] or None.
    """

    state: ArmholeState = "approach"
    depth_m: float = 0.0
    segment: int = 0
    event_time_s: float | None = None
    stuck_since_s: float | None = None
    last_axial_m: float | None = None
    events: list[tuple[float, str]] = field(default_factory=list)


@dataclass(frozen=True)
class ArmholeUpdate:
    """Result of one quasi-static update of an armhole.

    Attributes:
        force_on_gripper_n: (3,) force the garment applies to the gripper, world frame [N].
        required_force_n: axial force needed to slide at this instant [N].
        excess_m: how far the ring is pressed into the limb beyond the free clearance [m].
        sliding: the ring advanced this update.
    """

    force_on_gripper_n: F64
    required_force_n: float
    excess_m: float
    sliding: bool


_DOWN = np.array([0.0, 0.0, -1.0])
_DOWN.flags.writeable = False


def ring_frame(grasp_point: ArrayLike, approach_axis: ArrayLike, hang_m: float) -> tuple[F64, F64]:
    """Ring centre (3,) and unit normal (3,) for a ring hanging under gravity from the grasp point.

    The hang direction is world down projected on the ring plane (normal = the gripper approach axis).
    """
    g = np.asarray(grasp_point, dtype=float)
    n = np.asarray(approach_axis, dtype=float)
    n = n / vector_norm(n)
    h = _DOWN - (_DOWN @ n) * n
    hn = vector_norm(h)
    h = h / hn if hn > 1e-9 else np.zeros(3)
    return g + hang_m * h, n


class ArmholeModel:
    """Mechanics of one armhole on one arm chain (hand, forearm, upper arm; fingertips first).

    Args:
        params: T-shirt parameters (one trial's sampled values).
        chain: the arm's capsules from the fingertips to the shoulder.
    """

    def __init__(self, params: TShirtParams, chain: tuple[BodyCapsule, ...]) -> None:
        params.validate()
        self.params = params
        self.chain = chain
        self.offsets_m = np.concatenate([[0.0], np.cumsum([c.length_m for c in chain])])
        self.state = Armhole()
        self._pull = np.zeros(3)
        self._prev_clear = False  # the first sample only initialises the state
        self._tube = TubeParams(
            rest_radius_m=params.armhole_radius_m,
            rest_length_m=max(params.hang_m, 1e-3) * 2.0,
            hoop_stiffness_n_per_m2=0.0,  # a loose armhole: no fit pressure, friction from pressing only
            axial_stiffness_n_per_m=params.axial_stiffness_n_per_m,
            friction_coefficient=params.friction_coefficient,
            lateral_stiffness_n_per_m=params.lateral_stiffness_n_per_m,
        )

    @property
    def length_m(self) -> float:
        return float(self.offsets_m[-1])

    @property
    def goal_depth_m(self) -> float:
        """Deepest reachable depth (just before the shoulder) [m]."""
        return self.length_m - self.params.shoulder_stop_m

    def _event(self, t: float, state: ArmholeState, detail: str) -> None:
        self.state.state = state
        self.state.event_time_s = t
        self.state.events.append((t, detail))

    def _weight_force(self) -> F64:
        return np.array([0.0, 0.0, -0.5 * self.params.mass_kg * GRAVITY_M_S2])

    def update(self, t_s: float, grasp_point: ArrayLike, approach_axis: ArrayLike,
               body_pull_n: ArrayLike | None = None) -> ArmholeUpdate:
        """Advance the armhole for the gripper at ``grasp_point`` (3,) [m] with ``approach_axis`` (3,).

        ``body_pull_n`` (3,) [N] is the pull of the shirt body on this armhole's medial rim (the
        :func:`body_tension` of the other grasp; zero for a lone armhole): it moves the ring centre in its
        plane by ``pull / k_lat`` (the fabric between grasp and ring resists with the lateral stiffness), so
        where the other arm is changes how this ring meets its limb. The pull itself reaches the gripper
        through the ring; :class:`TShirtGarment` adds it to the gripper force.
        """
        pr = self.params
        c, n = ring_frame(grasp_point, approach_axis, pr.hang_m)
        self._pull = np.zeros(3) if body_pull_n is None else np.asarray(body_pull_n, dtype=float)
        if body_pull_n is not None and pr.lateral_stiffness_n_per_m > 0:
            pull = self._pull
            shift = (pull - (pull @ n) * n) / pr.lateral_stiffness_n_per_m
            ns = vector_norm(shift)
            if ns > pr.armhole_radius_m:  # the ring cannot leave the grasped edge
                shift *= pr.armhole_radius_m / ns
            c = c + shift
        st = self.state
        weight = self._weight_force()
        if st.state in ("missed", "dropped"):
            # a missed sleeve hangs from the gripper (dropped: nothing is held)
            f = weight if st.state == "missed" else np.zeros(3)
            return ArmholeUpdate(f, 0.0, 0.0, False)
        hand = self.chain[0]
        if st.state in ("approach", "caught_fingers"):
            return self._update_tip(t_s, c, n, hand, weight)
        return self._update_on_arm(t_s, c, n, weight)

    def _clearance(self, capsule: BodyCapsule, n: F64) -> tuple[float, float]:
        beta = math.acos(min(1.0, abs(float(n @ capsule.axis))))
        return self.params.armhole_radius_m * math.cos(beta) - capsule.radius_m, beta

    def _update_tip(self, t: float, c: F64, n: F64, hand: BodyCapsule, weight: F64) -> ArmholeUpdate:
        pr = self.params
        st = self.state
        proj = project_on_capsule(c, hand)
        d_lat = vector_norm(proj.lateral)
        clear, beta = self._clearance(hand, n)
        # the ring meets the hand when it arrives at the fingertip region (depth >= 0, within the hand's
        # length) close enough to touch it, coming from in front of the fingertips or from the side; a ring
        # passing the fingertip plane far beside the hand (e.g. while reaching) does not meet it
        engaged = d_lat < pr.armhole_radius_m + hand.radius_m + pr.engagement_margin_m
        here = engaged and 0.0 <= proj.depth_m <= hand.length_m
        was_clear = self._prev_clear
        self._prev_clear = not here
        if st.state == "approach":
            if not (here and was_clear):
                return ArmholeUpdate(weight, 0.0, 0.0, False)
            if d_lat <= clear + pr.entry_compliance_m:
                self._event(t, "on_arm", "entered")
                return self._update_on_arm(t, c, n, weight)
            if d_lat >= pr.armhole_radius_m * math.cos(beta) + hand.radius_m:
                self._event(t, "missed", "missed_arm")
                return ArmholeUpdate(weight, 0.0, 0.0, False)
            self._event(t, "caught_fingers", "caught_on_fingers")
            st.stuck_since_s = t
        # caught on the fingertips: the fabric between rim and grasp stretches (k_a) and its pull widens the
        # knit opening (r_eff = r + F / k_rim); the rim slips over the rounded fingertips into the opening
        # once the widened clearance reaches the offset (or the gripper brings the ring back within it)
        stretch = max(0.0, proj.depth_m)
        widen = pr.axial_stiffness_n_per_m * stretch / pr.rim_stretch_stiffness_n_per_m
        if d_lat <= clear + widen * math.cos(beta) + pr.entry_compliance_m and proj.depth_m >= 0.0:
            self._event(t, "on_arm", "freed_from_fingers")
            self._prev_clear = False
            st.stuck_since_s = None
            return self._update_on_arm(t, c, n, weight)
        if proj.depth_m < -pr.hang_m:
            self._event(t, "approach", "backed_off_fingers")
            self._prev_clear = True
            st.stuck_since_s = None
            return ArmholeUpdate(weight, 0.0, 0.0, False)
        f = -pr.axial_stiffness_n_per_m * stretch * hand.axis + weight
        self._check_hold(t, f)
        return ArmholeUpdate(f, float("inf"), d_lat - clear, False)

    def _check_hold(self, t: float, f: F64) -> None:
        # the pinch holds the armhole's pull and the shirt body's together
        if vector_norm(f + self._pull) > self.params.hold_force_n:
            self._event(t, "dropped", "garment_slipped_from_gripper")

    def _update_on_arm(self, t: float, c: F64, n: F64, weight: F64) -> ArmholeUpdate:
        pr = self.params
        st = self.state
        depth = st.depth_m
        k = int(np.searchsorted(self.offsets_m, depth, side="right") - 1)
        k = min(max(k, 0), len(self.chain) - 1)
        cap = self.chain[k]
        local = depth - self.offsets_m[k]
        proj = project_on_capsule(c, cap)
        d_lat = vector_norm(proj.lateral)
        clear, beta = self._clearance(cap, n)
        excess = max(0.0, d_lat - clear)
        lat_unit = proj.lateral / d_lat if d_lat > 1e-12 else np.zeros(3)
        mu = pr.friction_coefficient
        # garment weight draped on the limb grows with the covered length (share of one armhole)
        n_weight = 0.5 * pr.mass_kg * GRAVITY_M_S2 * min(1.0, depth / max(self.length_m, 1e-9))
        theta = math.atan2(excess, self._tube.rest_length_m) + beta
        n_press = pr.lateral_stiffness_n_per_m * excess
        f_req_extra = mu * (n_press + n_weight) * capstan_factor(mu, theta)
        virtual_grasp = cap.point_at_depth(proj.depth_m) + excess * lat_unit
        res = slide_opening(self._tube, cap, local, virtual_grasp, extra_resistance_n=f_req_extra)
        new_depth = self.offsets_m[k] + res.depth_m
        if res.slid_off and k == 0:
            self._event(t, "approach", "slid_off_fingers")
            self._prev_clear = True
            st.depth_m = 0.0
            return ArmholeUpdate(weight, res.required_force_n, excess, True)
        new_depth = min(new_depth, self.goal_depth_m)
        moved = new_depth - depth
        st.depth_m = max(0.0, new_depth)
        f = res.force_on_gripper_n + weight
        # sticking while being pulled: record onset (failure onset for the detector's delay)
        pulling = float(-(res.force_on_gripper_n @ cap.axis)) > 0.5 * max(res.required_force_n, 1e-9)
        if not res.sliding and pulling and st.depth_m < self.goal_depth_m - 1e-6:
            if st.stuck_since_s is None:
                st.stuck_since_s = t
        elif moved > 0:
            st.stuck_since_s = None
        self._check_hold(t, f)
        return ArmholeUpdate(f, res.required_force_n, excess, bool(res.sliding))


class BodyTension(NamedTuple):
    """The shirt body between the two grasped armhole edges at one instant.

    Attributes:
        tension_n: tension T of the body between the grasps [N] (0 when slack).
        pull_on_left_n: (3,) force of the body on the left grasp / armhole, pointing to the right grasp [N].
        neck_point_m: (3,) the neck opening's centre: on the grasp-to-grasp line when taut, hanging below its
            middle by ``sqrt((L_b/2)^2 - (D/2)^2)`` when slack [m].
    """

    tension_n: float
    pull_on_left_n: F64
    neck_point_m: F64


def body_tension(params: TShirtParams, grasp_left: ArrayLike, grasp_right: ArrayLike) -> BodyTension:
    """Tension of the shirt body between the two grasped edges (through the neck opening).

    The fabric between the armholes (shoulder seams, the neck opening pulled flat, the front and back panels)
    is a tension-only element of rest length ``L_b`` and stiffness ``k_b`` between the grasp points, distance
    ``D`` apart: ``T = k_b max(0, D - L_b)`` (a knit cannot push; below ``L_b`` it drapes). The pull on each
    grasp points to the other; the right grasp's pull is ``-pull_on_left_n``.
    """
    gl = np.asarray(grasp_left, dtype=float)
    gr = np.asarray(grasp_right, dtype=float)
    d = gr - gl
    dist = vector_norm(d)
    mid = 0.5 * (gl + gr)
    L = params.body_rest_width_m
    if dist <= L or dist < 1e-9:
        sag = math.sqrt(max(0.0, 0.25 * L * L - 0.25 * dist * dist))
        return BodyTension(0.0, np.zeros(3), mid + np.array([0.0, 0.0, -sag]))
    T = params.body_stiffness_n_per_m * (dist - L)
    return BodyTension(T, T * d / dist, mid)


class TShirtGarment:
    """The sleeveless T-shirt as a world-stepped garment: one armhole per gripper.

    Implements :class:`dressbot.sim.interfaces.GarmentCoupling`; register it with
    ``robot.sim.add_garment``. Each armhole is put between the fingers of its gripper before the trial
    (seed 001: the T-shirt is placed in the grippers); it is held from the first world step at which that
    gripper is closed, and let go (``dropped``, "released_by_gripper") if the gripper opens afterwards.
    While held, every :meth:`advance` runs :meth:`ArmholeModel.update` with the gripper's grasp point and
    approach axis (its z axis) — the same rules and parameters as a direct call — and returns the
    armhole's force on the gripper.

    The mechanics work in the frame of the body chains (the robot base frame of the T-shirt task);
    ``p_world_frame`` / ``R_world_frame`` place that frame in the world, so gripper states (world frame)
    are mapped into it and forces are mapped back.

    Args:
        params: the garment (one trial's sampled :class:`TShirtParams`).
        chains: gripper (arm) name -> the capsules of the body arm that armhole dresses, fingertips first.
        p_world_frame: origin (3,) [m] of the chains' frame in the world.
        R_world_frame: rotation (3, 3) of the chains' frame in the world.
    """

    def __init__(self, params: TShirtParams, chains: Mapping[str, tuple[BodyCapsule, ...]],
                 p_world_frame: ArrayLike = (0.0, 0.0, 0.0), R_world_frame: ArrayLike | None = None) -> None:
        self.armholes = {arm: ArmholeModel(params, chain) for arm, chain in chains.items()}
        self._p = np.asarray(p_world_frame, dtype=float).reshape(3)
        self._R = np.eye(3) if R_world_frame is None else np.asarray(R_world_frame, dtype=float).reshape(3, 3)
        self._held = dict.fromkeys(self.armholes, False)
        #: the last update of each armhole (None before it was first held)
        self.last_update: dict[str, ArmholeUpdate | None] = dict.fromkeys(self.armholes, None)
        #: the shirt body at the last advance (None unless both armholes were held)
        self.body: BodyTension | None = None

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, Any]) -> dict[str, F64]:
        """Advance each held armhole to the gripper's state at ``t_s`` [s]; forces (3,) [N], world frame.

        With both armholes held (garment with a ``left`` and a ``right`` armhole), the shirt body between
        them (:func:`body_tension`, from both grasp points) pulls each armhole towards the other grasp: it
        shifts each ring (:meth:`ArmholeModel.update`) and adds to each gripper's force.
        """
        out: dict[str, F64] = {}
        poses: dict[str, tuple[F64, F64]] = {}
        for arm, model in self.armholes.items():
            g = grippers.get(arm)
            if g is None:
                continue
            if not g.closed:
                if self._held[arm] and model.state.state != "dropped":
                    model._event(t_s, "dropped", "released_by_gripper")
                self._held[arm] = False
                out[arm] = np.zeros(3)
                continue
            if not self._held[arm] and model.state.state == "dropped":
                out[arm] = np.zeros(3)  # nothing to pick up again: the armhole fell
                continue
            self._held[arm] = True
            R_g = np.asarray(g.R_world, dtype=float)
            poses[arm] = (self._R.T @ (np.asarray(g.p_world_m, dtype=float) - self._p), self._R.T @ R_g[:, 2])
        pulls: dict[str, F64] = {}
        self.body = None
        if "left" in poses and "right" in poses and all(
                self.armholes[a].state.state != "dropped" for a in ("left", "right")):
            self.body = body_tension(self.armholes["left"].params, poses["left"][0], poses["right"][0])
            pulls = {"left": self.body.pull_on_left_n, "right": -self.body.pull_on_left_n}
        for arm, (p, axis) in poses.items():
            pull = pulls.get(arm)
            upd = self.armholes[arm].update(t_s, p, axis, pull)
            self.last_update[arm] = upd
            f = upd.force_on_gripper_n if pull is None or self.armholes[arm].state.state == "dropped" \
                else upd.force_on_gripper_n + pull
            out[arm] = self._R @ f
        return out

    def holds(self, arm: str) -> bool:
        """Whether gripper ``arm`` holds its armhole (closed on it, not slipped out)."""
        return bool(self._held.get(arm, False)) and self.armholes[arm].state.state != "dropped"


def sample_tshirt_params(base: TShirtParams, rng: np.random.Generator) -> TShirtParams:
    """One trial's garment: mu ~ U(friction_min, friction_max) (default 0.3-0.6); armhole radius and hang vary
    with how it was put in the grippers.

    Distributions (docs/tshirt.md): mu uniform on [base.friction_min, base.friction_max] (default [0.3, 0.6]:
    knit fabric on skin/soft PVC, GARMENTS.md);
    armhole radius ~ N(r, 4 mm) (drape of the opening); hang ~ N(hang, 8 mm) (where the edge was grasped).
    """
    return replace(
        base,
        friction_coefficient=float(rng.uniform(base.friction_min, base.friction_max)),
        armhole_radius_m=float(max(0.04, base.armhole_radius_m + rng.normal(0.0, 0.004))),
        hang_m=float(max(0.02, base.hang_m + rng.normal(0.0, 0.008))),
    )

"""The T-shirt of seed 001 as MuJoCo flex cloth in a world trial: one flex sleeve per gripper.

:class:`FlexTShirtCoupling` is a world-stepped garment (``GarmentCoupling`` of ``dressbot.sim.interfaces``,
like the reduced-order :class:`~dressbot.garments.tshirt.TShirtGarment` it stands in for): the task hands
it over and changes it only by moving and closing the grippers. Its cloth (:class:`ShirtCloth`, stepped,
pinched and checked for divergence by :class:`~dressbot.garments.flex.coupling.PinchedCloth`, as the flex
glove is) is built at the world's first step, where the grippers then are:

* **Sleeves**: per arm the sleeve of ``garments.flex.sleeve`` (:meth:`FlexSleeve.from_tshirt` of the trial's
  sampled ``TShirtParams``: armhole radius, length ``2 hang``, friction), its armhole in the plane normal to
  the gripper's approach axis (its z axis, as ``TShirtGarment`` reads it), the centre ``hang`` below the
  grasp point (``garments.tshirt.ring_frame``), the sleeve trailing away from the shoulder; material
  ``sleeve.JERSEY``; gravity on.
* **Person**: both mannequin arms' capsule chains (hand, forearm, upper arm) as static geoms; the torso and
  head are not in the cloth's model (the sleeve cannot stop at the armpit; the reduced-order ring stops
  ``shoulder_stop_m`` before the shoulder).
* **Grasp** (pinched vertices): a closing gripper pinches its sleeve's grasp vertices
  (``FlexSleeve.grasp_vertices``: the armhole's top edge, below the grasp point by the strap the gripper
  holds; ``docs/cloth.md``), held at their offsets in the gripper's frame (the grippers' mocap bodies turn
  with the grippers). The pinch slips (``dropped``, ``garment_slipped_from_gripper``) when the median of the
  grasp force over the last :data:`SLIP_WINDOW` world steps exceeds ``TShirtParams.hold_force_n`` (a
  sustained pull, not the one-step solver spikes of a rigid hold), checked, as ``ArmholeModel`` checks it,
  only once the armhole meets the arm (caught on the fingers or on the arm); opening the gripper lets go.
* **Shirt body**: not cloth. The reduced-order tension element between the two grasps
  (``garments.tshirt.body_tension``) pulls each gripper towards the other, and the body's weight (half the
  shirt's ``mass_kg`` per armhole, less the sleeve's own) hangs on each gripper: both are added to the
  force the sleeve pulls that gripper with, as ``TShirtGarment`` adds them; the cloth does not feel them
  (applied to the 0.3-g rim vertices instead, 0.2-1 N stretched the rim 5x within a world step through the
  soft constraints: the cloth diverged).
* **State read from the cloth** (:class:`ClothArmhole`, the ``Armhole`` record the T-shirt trial's
  evaluation reads): the free rim's centre gives the depth along the chain (``sleeve.chain_depth``);
  ``on_arm`` when the free rim winds around the limb there (``entered``); ``caught_fingers`` when the
  grippers' ring centre is past the fingertips while the rim, not around, lags it by more than
  :attr:`FlexShirtSpec.stuck_lag_m` (``caught_on_fingers``); ``missed`` when the grippers' ring centre is
  past the wrist and the rim is not around (``missed_arm``); an ``on_arm`` rim that stops winding around
  goes back to ``approach`` (``slid_off_fingers``). An ``on_arm`` rim lagging the grippers by more than
  ``stuck_lag_m`` is stuck (``stuck_since_s``).

Frames: the cloth's model is built in the frame of the chains (the T-shirt task's robot base frame, z up);
gripper states (world frame) are mapped into it, forces back (``PinchedCloth``'s frame).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.flex.coupling import Gripper, PinchedCloth, cloth_scene_mjcf, mesh_edges, pinch_mjcf
from dressbot.garments.flex.sleeve import GRAVITY_M_S2, JERSEY, FlexSleeve, _frame, chain_depth
from dressbot.garments.flex.tube import FlexMaterial, _winds_around_axis
from dressbot.garments.tshirt import Armhole, ArmholeState, TShirtParams, body_tension, ring_frame

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
#: world steps over which the grasp force's median decides a slip out of the pinch
SLIP_WINDOW = 5


@dataclass(frozen=True)
class FlexShirtSpec:
    """Resolution and choices of the flex T-shirt.

    Attributes:
        n_around, n_along: vertices around / rings along each sleeve (``FlexSleeve``; docs/cloth.md: 12 x 5).
        stuck_lag_m: a rim lagging the grippers' ring centre by more than this along the chain is stuck
            (``pull_sleeve_over_arm``'s rule, more than the armhole's radius; our choice).
        timestep_s: physics step of the cloth (must equal the world's).
    """

    n_around: int = 12
    n_along: int = 5
    stuck_lag_m: float = 0.1
    timestep_s: float = 0.002

    def __post_init__(self) -> None:
        for name in ("stuck_lag_m", "timestep_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"FlexShirtSpec.{name}: expected a finite value > 0, got {v}")


#: the resolution of a trial's flex T-shirt
DEFAULT_SHIRT_SPEC = FlexShirtSpec()


@dataclass
class ClothArmhole:
    """One armhole read from the cloth: the reduced-order ``Armhole`` record (state, depth, events) the
    T-shirt trial's evaluation reads, and the chain it dresses."""

    chain: tuple[BodyCapsule, ...]
    params: TShirtParams
    state: Armhole = field(default_factory=Armhole)

    def event(self, t_s: float, state: ArmholeState, detail: str) -> None:
        self.state.state = state
        self.state.event_time_s = t_s
        self.state.events.append((t_s, detail))


def trial_sleeve(params: TShirtParams, spec: FlexShirtSpec) -> FlexSleeve:
    """The sleeve of a trial's sampled shirt (``FlexSleeve.from_tshirt``'s geometry). Its grasp points sit
    where the rim is ``hang`` above the armhole centre, as ``FlexSleeve`` puts them; where that is closer to
    the top than half a vertex spacing (a sampled hang just below the radius: both points would fall on the
    top vertex), they are the two vertices beside the top, as for a hang of a radius or more."""
    r, hang = params.armhole_radius_m, params.hang_m
    step = 360.0 / spec.n_around
    angle = math.degrees(math.acos(min(1.0, hang / r)))
    if round((90.0 - angle) / step) == round((90.0 + angle) / step):
        angle = step
    return FlexSleeve(armhole_radius_m=r, length_m=2.0 * max(hang, 1e-3), hang_m=hang, n_around=spec.n_around,
                      n_along=spec.n_along, grasp_angle_deg=angle)


def _fmt(values: ArrayLike) -> str:
    return " ".join(f"{v:.6g}" for v in np.asarray(values).ravel())


class ShirtCloth(PinchedCloth):
    """The sleeves' compiled model (see the module docstring), built at the grippers' poses.

    Args:
        params: the trial's T-shirt.
        chains: arm -> (hand, forearm, upper arm) capsules, model frame.
        grasp_m: arm -> (grasp point (3,) [m], approach axis (3,)) of each gripper now, model frame.
        spec, material: resolution and fabric.
        p_world_frame, R_world_frame: the model frame in the world.
    """

    follow_orientation = True

    def __init__(self, params: TShirtParams, chains: Mapping[str, tuple[BodyCapsule, ...]],
                 grasp_m: Mapping[str, tuple[F64, F64]], spec: FlexShirtSpec, material: FlexMaterial,
                 p_world_frame: F64, R_world_frame: F64) -> None:
        self.params = params
        self.sleeve = trial_sleeve(params, spec)
        self.material = material
        arms = tuple(chains)
        tube = self.sleeve.tube()
        tri = tube.triangles()
        n_v = tube.n_vertices
        self.vert0 = {a: i * n_v for i, a in enumerate(arms)}
        flexes: list[str] = []
        mass = material.mass_per_area_kg_m2 * tube.area_m2()
        self.sleeve_mass_kg = mass
        for a in arms:
            p, axis = grasp_m[a]
            R, _ = _frame(np.asarray(axis, dtype=float))
            centre = p - self.sleeve.hang_m * R[:, 1]
            v = tube.vertices_local() @ R.T + centre
            flexes.append(
                f'    <flexcomp name="sleeve_{a}" type="direct" dim="2" radius="{material.thickness_m / 2.0:.6g}" '
                f'mass="{mass:.6g}" point="{_fmt(v)}" element="{_fmt(tri)}" rgba="0.2 0.5 0.9 1">\n'
                f'      <edge equality="true" solref="{material.edge_timeconst_s} 1"/>\n'
                f'      <contact selfcollide="none" condim="3" friction="{material.friction} 0.005 0.0001" '
                f'solref="{material.contact_timeconst_s} 1"/>\n'
                f'    </flexcomp>')
        geoms = "\n".join(
            f'    <geom name="{c.name}" type="capsule" fromto="{_fmt(c.base_array)} {_fmt(c.tip_array)}" '
            f'size="{c.radius_m:.6g}" friction="{material.friction:.6g} 0.005 0.0001" rgba="0.85 0.65 0.55 1"/>'
            for a in arms for c in chains[a])
        grips, pinches = pinch_mjcf(arms, [f"sleeve_{a}_{k}" for a in arms for k in range(n_v)])
        xml = cloth_scene_mjcf("flex_tshirt", spec.timestep_s, -GRAVITY_M_S2, material.impratio,
                               [geoms, grips, *flexes], [pinches])
        edges = np.concatenate([mesh_edges(tri) + self.vert0[a] for a in arms])
        super().__init__(xml, arms, edges, "flex T-shirt", p_world_frame, R_world_frame)

    def pinch_candidates(self, arm: str, p_grip_m: F64) -> I64:
        """The arm's sleeve's grasp vertices (the armhole's top edge)."""
        return (self.vert0[arm] + self.sleeve.grasp_vertices()).astype(np.int64)

    def rim(self, arm: str) -> I64:
        """The arm's armhole rim vertices."""
        return self.vert0[arm] + np.arange(self.sleeve.n_around)

    def free_rim(self, arm: str) -> I64:
        """The rim vertices the gripper does not hold."""
        return self.vert0[arm] + np.setdiff1d(np.arange(self.sleeve.n_around), self.sleeve.grasp_vertices())

    def describe_pinch(self, vertices: I64) -> str:
        return f"{len(vertices)} armhole vertices" if len(vertices) else "nothing in reach"

    def sleeve_segments(self, arm: str) -> list[tuple[F64, F64, float]]:
        """The arm's sleeve as capsules, ring centroid to ring centroid (radius: the ring's mean distance from
        its centroid) [m], world frame."""
        pos = self.vertices_world()
        n = self.sleeve.n_around
        rings = [pos[self.vert0[arm] + j * n: self.vert0[arm] + (j + 1) * n] for j in range(self.sleeve.n_along)]
        c = [r.mean(axis=0) for r in rings]
        rad = [float(np.mean(np.linalg.norm(r - cj, axis=1))) for r, cj in zip(rings, c, strict=True)]
        return [(c[k], c[k + 1], 0.5 * (rad[k] + rad[k + 1])) for k in range(len(c) - 1)]


class FlexTShirtCoupling:
    """The T-shirt as flex sleeves, advanced by the world from the grippers' states (module docstring).

    Args:
        params: the trial's garment (sampled ``TShirtParams``).
        chains: gripper (arm) name -> the capsules of the body arm its armhole dresses, fingertips first,
            in the chains' frame.
        p_world_frame, R_world_frame: the chains' frame in the world.
        spec: resolution and choices (default :data:`DEFAULT_SHIRT_SPEC`).
        material: the fabric (default ``sleeve.JERSEY`` with the trial's friction coefficient).
    """

    def __init__(self, params: TShirtParams, chains: Mapping[str, tuple[BodyCapsule, ...]],
                 p_world_frame: ArrayLike = (0.0, 0.0, 0.0), R_world_frame: ArrayLike | None = None,
                 spec: FlexShirtSpec | None = None, material: FlexMaterial | None = None) -> None:
        params.validate()
        if not chains:
            raise InputError("FlexTShirtCoupling.chains: expected at least one arm chain, got none")
        self.params = params
        self.chains = dict(chains)
        self.spec = spec or DEFAULT_SHIRT_SPEC
        self.material = material or replace(JERSEY, friction=params.friction_coefficient)
        self._p = np.asarray(p_world_frame, dtype=float).reshape(3)
        self._R = np.eye(3) if R_world_frame is None else np.asarray(R_world_frame, dtype=float).reshape(3, 3)
        self.armholes = {a: ClothArmhole(c, params) for a, c in self.chains.items()}
        #: the cloth (None before the world's first step)
        self.cloth: ShirtCloth | None = None
        self._force_hist: dict[str, deque[float]] = {a: deque(maxlen=SLIP_WINDOW) for a in self.chains}
        self._held = dict.fromkeys(self.chains, False)

    # ------------------------------------------------------------------ GarmentCoupling
    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, Gripper]) -> dict[str, F64]:
        mine = {a: g for a, g in grippers.items() if a in self.chains}
        if self.cloth is None:
            grasp = {a: self._local(g) for a, g in mine.items()}
            missing = [a for a in self.chains if a not in grasp]
            if missing:
                raise InputError(f"FlexTShirtCoupling: no gripper for the armhole(s) of {missing}")
            self.cloth = ShirtCloth(self.params, self.chains, grasp, self.spec, self.material, self._p, self._R)
        cloth = self.cloth
        forces = cloth.advance(t_s, dt_s, mine)
        body = self._body_forces(cloth, mine)
        total = {a: forces[a] + self._R @ body[a] if a in body else forces[a] for a in mine}
        for a, g in mine.items():
            self._read(cloth, a, t_s, g, total)
        out = {a: np.zeros(3) for a in grippers}
        out.update({a: total[a] for a in mine if cloth.holds(a)})
        return out

    def holds(self, arm: str) -> bool:
        return self.cloth is not None and self.cloth.holds(arm)

    # ------------------------------------------------------------------ internals
    def _local(self, g: Gripper) -> tuple[F64, F64]:
        R = self._R.T @ np.asarray(g.R_world, dtype=float)
        return self._R.T @ (np.asarray(g.p_world_m, dtype=float) - self._p), R[:, 2]

    def _body_forces(self, cloth: ShirtCloth, grippers: Mapping[str, Gripper]) -> dict[str, F64]:
        """The shirt body's pull and weight on each holding gripper (module docstring) [N], model frame."""
        pr = self.params
        held = [a for a in self.chains if cloth.holds(a)]
        w = np.array([0.0, 0.0, -max(0.0, 0.5 * pr.mass_kg - cloth.sleeve_mass_kg) * GRAVITY_M_S2])
        out = {a: w.copy() for a in held}
        if {"left", "right"} <= set(held) and {"left", "right"} <= set(grippers):
            body = body_tension(pr, self._local(grippers["left"])[0], self._local(grippers["right"])[0])
            out["left"] = out["left"] + body.pull_on_left_n
            out["right"] = out["right"] - body.pull_on_left_n
        return out

    def _read(self, cloth: ShirtCloth, arm: str, t_s: float, g: Gripper, forces: Mapping[str, F64]) -> None:
        """The armhole's state from the cloth after a step (module docstring)."""
        hole = self.armholes[arm]
        st = hole.state
        chain = hole.chain
        pr, spec = self.params, self.spec
        if st.state == "dropped":
            return
        if cloth.holds(arm):
            self._held[arm] = True
            hist = self._force_hist[arm]
            hist.append(float(np.linalg.norm(forces[arm])))
            # as ArmholeModel: the hold is checked once the armhole meets the arm (caught on it or on it)
            meets = st.state in ("caught_fingers", "on_arm")
            if meets and len(hist) == SLIP_WINDOW and float(np.median(hist)) > pr.hold_force_n:
                cloth.release(arm)
                hole.event(t_s, "dropped", "garment_slipped_from_gripper")
                return
        elif self._held[arm]:
            hole.event(t_s, "dropped", "released_by_gripper")
            return
        pos = cloth.mj_data.flexvert_xpos
        free = pos[cloth.free_rim(arm)]
        depth, k = chain_depth(free.mean(axis=0), chain)
        cap = chain[k]
        s = float(np.mean(np.clip((free - cap.tip_array) @ cap.axis, 0.0, cap.length_m)))
        rel = free - cap.point_at_depth(s)
        Rc, _ = _frame(cap.axis)
        around = depth > 0.0 and _winds_around_axis(np.column_stack([rel @ Rc[:, 0], rel @ Rc[:, 1]]))
        p, axis = self._local(g)
        centre, _ = ring_frame(p, axis, pr.hang_m)
        grip_depth, _ = chain_depth(centre, chain)
        lag = grip_depth - depth
        if around:
            if st.state != "on_arm":
                hole.event(t_s, "on_arm", "entered" if st.state == "approach" else "freed_from_fingers")
            st.depth_m = float(depth)
            st.segment = int(k)
            if lag > spec.stuck_lag_m:
                if st.stuck_since_s is None:
                    st.stuck_since_s = t_s
            else:
                st.stuck_since_s = None
            return
        if st.state == "on_arm":
            hole.event(t_s, "approach", "slid_off_fingers")
            st.depth_m = 0.0
            st.stuck_since_s = None
        if st.state in ("approach", "caught_fingers") and grip_depth > chain[0].length_m:
            hole.event(t_s, "missed", "missed_arm")
        elif st.state == "approach" and grip_depth > 0.0 and lag > spec.stuck_lag_m:
            hole.event(t_s, "caught_fingers", "caught_on_fingers")
            st.stuck_since_s = t_s

    # ------------------------------------------------------------------ read-out
    @property
    def diverged(self) -> str:
        return self.cloth.diverged if self.cloth is not None else ""

    @property
    def n_vertices(self) -> int:
        return self.cloth.n_vertices if self.cloth is not None else 0

    @property
    def real_time_factor(self) -> float:
        return self.cloth.real_time_factor if self.cloth is not None else float("inf")

    @property
    def events(self) -> list[tuple[float, str, str]]:
        return self.cloth.events if self.cloth is not None else []

    def cloth_lines(self) -> list[tuple[F64, F64]]:
        """The sleeves' mesh drawn as lines, world frame [m]: each ring's edges and the edges along the sleeve
        between rings (the quads' diagonals left out); [] before the first step."""
        if self.cloth is None:
            return []
        pos = self.cloth.vertices_world()
        n, rings = self.spec.n_around, self.spec.n_along
        out: list[tuple[F64, F64]] = []
        for a in self.chains:
            v0 = self.cloth.vert0[a]
            for j in range(rings):
                for i in range(n):
                    k = v0 + j * n + i
                    out.append((pos[k], pos[v0 + j * n + (i + 1) % n]))
                    if j + 1 < rings:
                        out.append((pos[k], pos[k + n]))
        return out

    def cloth_segments(self) -> dict[str, tuple[F64, F64, float]]:
        """The sleeves as capsules for an episode file (``cloth_<arm>_<k>``), world frame; {} before the
        first step."""
        if self.cloth is None:
            return {}
        return {f"cloth_{a}_{k}": seg for a in self.chains for k, seg in enumerate(self.cloth.sleeve_segments(a))}

    def cloth_segment_names(self) -> list[str]:
        """Names of :meth:`cloth_segments` (fixed for this shirt)."""
        return [f"cloth_{a}_{k}" for a in self.chains for k in range(self.spec.n_along - 1)]


__all__ = ["DEFAULT_SHIRT_SPEC", "ClothArmhole", "FlexShirtSpec", "FlexTShirtCoupling", "ShirtCloth", "trial_sleeve"]

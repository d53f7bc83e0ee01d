"""The whole glove as MuJoCo flex cloth on the seed 000 hand, stepped with the world's grippers.

:class:`FlexGloveCoupling` is a world-stepped garment (``GarmentCoupling`` of ``dressbot.sim.interfaces``,
like :class:`~dressbot.garments.glove_coupling.GloveCoupling`): after every world step it moves one mocap
body per gripper in its own flex model to the gripper's grasp point (linearly over the step's physics
sub-steps), steps the cloth, and returns the force the fabric pulls each gripper with. A task changes the
glove only by moving and closing grippers:

* **Cloth**: one flex tube per glove part (``flexcomp type="direct" dim="2"``, the edge-equality cloth of
  ``garments.flex.tube``): the palm/wrist tube (an elliptical section, the wrist opening held as the
  reduced-order model holds it: its half widths are ``GloveModel.rim_half_widths_m`` at the start depth)
  and a circular tube per glove finger (radius ``GloveModel.finger_tubes[i].rest_radius_m``, length
  ``glove_finger_length_m[i]``, closed at its tip by a cap vertex). Each tube starts where the
  reduced-order initial state puts that part (the skeleton ``c_k1 -> c_k2`` of ``GloveModel``), so both
  models start from one initial condition. The finger tubes are sewn to the palm tube: each rim vertex of
  a finger tube is held at its initial offset from the nearest palm vertex by a point constraint (a seam;
  our simplification of the glove's cut pattern). Tubes do not collide with each other (fabric
  self-collision off, as in ``tube.py``); gravity is off (``tube.py``: a glove's fabric weighs grams, its
  knit keeps its shape).
* **Hand**: static capsules in the flex model: the five finger capsules of ``GloveHand`` and the palm as
  four rays from the wrist to the index..little knuckles (radius :attr:`FlexGloveSpec.palm_ray_radius_m`;
  our choice: the flat palm is ~25 mm thick). The world's grippers do not collide with the cloth; they
  act on it only by pinching.
* **Grasping** (pinched vertices, ``coupling.PinchedCloth``): when a gripper closes, every cloth vertex within
  :attr:`FlexGloveSpec.pinch_radius_m` of its grasp point is held to that gripper's mocap body at its
  current offset by a stiff point constraint (dragged, never teleported: ``tube.py``); nothing within
  reach is a closed, empty gripper. Opening it lets go. The force on the gripper is minus the sum of its
  constraints' forces.
* **State read from the cloth** (:meth:`FlexGloveCoupling.read_state`): after every world step the
  reduced-order ``GloveState`` of ``model`` is set from the cloth's geometry, so perception (the painted
  proxies), the counted oracle, scoring and episodes read the cloth: the wrist opening's depth, the palm's
  fold, which hand fingers each glove finger's rim winds around (``contains``) and at what depth, and a
  free opening's place. Each glove finger's outcome (:func:`finger_outcome`: entered / caught / folded /
  slid off) is classified from the same geometry.
* **Divergence** (issue 13 item 6): every ``coupling.CHECK_EVERY`` physics steps the cloth is checked for
  non-finite positions and for an edge stretched beyond ``tube.MAX_EDGE_STRETCH`` of its rest length; the
  coupling then freezes and raises :class:`~dressbot.core.errors.SimulationDiverged`, which the trial
  ends as ``diverged``.

The stepping, pinching and divergence checks are :class:`~dressbot.garments.flex.coupling.PinchedCloth`'s
(shared with the flex T-shirt, ``garments.flex.shirt``); this module builds the glove and reads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.flex.coupling import PinchedCloth, cloth_scene_mjcf, mesh_edges, pinch_mjcf
from dressbot.garments.flex.tube import FlexMaterial, FlexTube, _winds_around_axis, body_contacts
from dressbot.garments.glove import N_FINGERS, GloveModel
from dressbot.garments.glove_coupling import FingerEntry

F64 = NDArray[np.float64]
FingerOutcome = Literal["entered", "caught", "folded", "slid_off", "on_other"]
#: a rim counts as around a hand finger only this far (or more) below its tip [m] (our choice: the
#: entered depth of ``tube.pull_onto_tip`` is 10 mm; a shallow 5 mm keeps the Table I start states, whose
#: contained fingers sit 0-15 mm deep, mostly readable)
AROUND_DEPTH_M = 0.0
#: a glove finger whose tip cap has come within this fraction of its rest length of its opening is folded
FOLDED_FRACTION = 0.5
#: time constant of the seams between the finger tubes and the palm tube [s] (the fabric's edges')
SEAM_TIMECONST_S = 0.02
#: the glove's fabric (``FlexMaterial``'s knit-glove defaults; the trial's friction replaces its friction)
GLOVE_KNIT = FlexMaterial(edge_timeconst_s=0.004)


@dataclass(frozen=True)
class FlexGloveSpec:
    """Resolution and choices of the flex glove.

    Attributes:
        fingers: the glove fingers built as cloth (default all five: the whole glove); a partial glove
            (the wrist tube and the finger(s) a trial acts on) leaves the others to the reduced-order state.
        n_around_finger, n_along_finger: vertices around / rings along a finger tube (+1 cap vertex).
        n_around_palm, n_along_palm: the same for the palm/wrist tube.
        palm_ray_radius_m: radius of the four palm capsules (our choice: half the palm's ~25 mm thickness).
        palm_half_height_m: the palm tube's half height across the hand (dorsal axis): the palm rays'
            radius and 10 mm of ease (our choice).
        pinch_radius_m: a closing gripper pinches the vertices within this distance of its grasp point
            (our choice: Baxter's closed jaws are ~16 mm wide, ``robots/baxter.py``).
        timestep_s: physics step of the cloth (must equal the world's).
    """

    fingers: tuple[int, ...] = (0, 1, 2, 3, 4)
    n_around_finger: int = 10
    n_along_finger: int = 5
    n_around_palm: int = 20
    n_along_palm: int = 6
    palm_ray_radius_m: float = 0.012
    palm_half_height_m: float = 0.022
    pinch_radius_m: float = 0.016
    timestep_s: float = 0.002

    def __post_init__(self) -> None:
        if not self.fingers or any(not 0 <= i < N_FINGERS for i in self.fingers) or len(set(self.fingers)) != len(
                self.fingers):
            raise InputError(f"FlexGloveSpec.fingers: expected distinct glove fingers in 0..4, got {self.fingers}")
        for name in ("palm_ray_radius_m", "palm_half_height_m", "pinch_radius_m", "timestep_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"FlexGloveSpec.{name}: expected a finite value > 0, got {v}")

    @property
    def whole(self) -> bool:
        """Every glove finger is cloth."""
        return len(self.fingers) == N_FINGERS

    @property
    def label(self) -> str:
        """``"whole glove"`` or the partial glove's parts."""
        return "whole glove" if self.whole else "wrist tube + glove finger(s) " + ",".join(map(str, self.fingers))


def _frame(axis: F64, lateral_hint: F64) -> tuple[F64, F64, F64]:
    z = axis / max(float(np.linalg.norm(axis)), 1e-12)
    x = lateral_hint - float(lateral_hint @ z) * z
    if float(np.linalg.norm(x)) < 1e-9:
        x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.cross(z, [1.0, 0.0, 0.0])
    x = x / float(np.linalg.norm(x))
    return x, np.cross(z, x), z


def tube_vertices(start_m: F64, end_m: F64, lateral: F64, half_widths_m: tuple[float, float],
                  half_height_m: float, n_around: int, n_along: int, cap: bool,
                  ring_normal: F64 | None = None) -> F64:
    """World vertices (n_around * n_along (+1), 3) of a tube from its rim centre ``start_m`` to ``end_m``
    [m]: rings of an ellipse with half widths ``(towards -lateral, towards +lateral)`` and ``half_height_m``
    across, rim ring first (vertex 0 at +lateral), in planes normal to ``ring_normal`` (default: the tube's
    direction; the palm's rings lie in the hand's cross-section, as the reduced-order model holds the
    wrist opening, so a folded palm is sheared, not turned); ``cap``: a last vertex closing the far end."""
    direction = np.asarray(end_m, dtype=float) - start_m
    x, y, z = _frame(direction if ring_normal is None else np.asarray(ring_normal, dtype=float),
                     np.asarray(lateral, dtype=float))
    if float(direction @ z) < 0:
        y, z = -y, -z
    a = 2.0 * np.pi * np.arange(n_around) / n_around
    c = np.cos(a)
    w = np.where(c >= 0.0, half_widths_m[1], half_widths_m[0])
    ring = (w * c)[:, None] * x + (half_height_m * np.sin(a))[:, None] * y
    out = [start_m + t * (end_m - start_m) + ring for t in np.linspace(0.0, 1.0, n_along)]
    if cap:
        r = 0.5 * (half_widths_m[0] + half_widths_m[1])
        out.append((np.asarray(end_m, dtype=float) + 0.5 * r * z)[None, :])
    return np.concatenate(out)


def tube_triangles(n_around: int, n_along: int, cap: bool) -> NDArray[np.int64]:
    """Triangles of :func:`tube_vertices`' mesh (the ``FlexTube`` topology, plus the cap's fan)."""
    tri = FlexTube(0.01, 0.01, n_around, n_along).triangles()
    if not cap:
        return tri
    last, c = (n_along - 1) * n_around, n_along * n_around
    fan = np.array([(last + i, c, last + (i + 1) % n_around) for i in range(n_around)], dtype=np.int64)
    return np.concatenate([tri, fan])


def glove_hand_capsules(model: GloveModel, palm_ray_radius_m: float) -> tuple[BodyCapsule, ...]:
    """The hand as the cloth collides with it: the five finger capsules and four palm rays (wrist ->
    index..little knuckles)."""
    hand = model.hand
    caps = [BodyCapsule(f"hand_finger_{j}", f.base, f.tip, f.radius_m) for j, f in enumerate(hand.fingers)]
    for j in range(1, N_FINGERS):
        caps.append(BodyCapsule(f"hand_palm_{j}", hand.root.base, hand.fingers[j].base, palm_ray_radius_m))
    return tuple(caps)


@dataclass
class _Part:
    """One tube of the glove in the compiled model."""

    name: str
    finger: int  # glove finger, -1: the palm/wrist tube
    n_around: int
    n_along: int
    vert0: int  # first vertex in flexvert_xpos
    n_vert: int
    rest_length_m: float
    edges: NDArray[np.int64]

    @property
    def rim(self) -> NDArray[np.int64]:
        return self.vert0 + np.arange(self.n_around)

    @property
    def far(self) -> NDArray[np.int64]:
        return self.vert0 + (self.n_along - 1) * self.n_around + np.arange(self.n_around)


def _fmt(values: F64 | NDArray[np.int64]) -> str:
    return " ".join(f"{v:.6g}" for v in np.asarray(values).ravel())


class FingerState(NamedTuple):
    """A glove finger's rim read from the cloth: the hand fingers it winds around (deepest first, at most
    two), the depth along the first [m], and its outcome class."""

    contains: tuple[int, ...]
    depth_m: float
    outcome: FingerOutcome


def finger_outcome(rim_m: F64, far_m: F64, rest_length_m: float, own: BodyCapsule, contains: tuple[int, ...],
                   own_index: int, radius_m: float) -> FingerOutcome:
    """Outcome class of one glove finger from its cloth (seed 000's events on a fingertip):

    * ``entered``: its rim winds around its own hand finger (``contains`` is its own finger);
    * ``on_other``: around another hand finger (misplaced);
    * ``folded``: not around a finger, and its tip cap within :data:`FOLDED_FRACTION` of its rest length
      of its opening (the tube is bunched or turned in);
    * ``caught``: not around, and the rim's centre lies within the rim's radius of its own finger's tip,
      not yet past it along the finger (sitting on the tip);
    * ``slid_off``: otherwise (beside the finger).
    """
    if contains:
        return "entered" if contains[0] == own_index else "on_other"
    c = rim_m.mean(axis=0)
    if float(np.linalg.norm(far_m - c)) < FOLDED_FRACTION * rest_length_m:
        return "folded"
    v = c - own.tip_array
    along = float(v @ own.axis)  # > 0: past the tip, into the finger
    lateral = float(np.linalg.norm(v - along * own.axis))
    if lateral <= radius_m + own.radius_m and -radius_m <= along <= AROUND_DEPTH_M + own.radius_m:
        return "caught"
    return "slid_off"


#: the resolution a trial's flex glove is built with (``tasks.glove.backend``; the benchmark's sweep sets it)
DEFAULT_SPEC = FlexGloveSpec()


class FlexGloveCoupling(PinchedCloth):
    """The glove as flex cloth, advanced by the world from the grippers' states (see the module docstring).

    Args:
        model: the reduced-order glove whose initial state places the cloth and whose state is then
            read from the cloth after every step (:meth:`read_state`).
        arms: the grippers' names (the world's arm names).
        spec: resolution and choices (default :data:`DEFAULT_SPEC`).
        material: the fabric (default ``FlexMaterial`` with the trial's friction coefficient).
    """

    def __init__(self, model: GloveModel, arms: tuple[str, ...], spec: FlexGloveSpec | None = None,
                 material: FlexMaterial | None = None) -> None:
        self.model = model
        self.spec = spec or DEFAULT_SPEC
        self.material = material or replace(GLOVE_KNIT, friction=model.params.friction_coefficient)
        self.arms = tuple(arms)
        xml, self.parts = self._mjcf()
        super().__init__(xml, self.arms, np.concatenate([p.edges for p in self.parts]), "flex glove")
        m = self.mj_model
        self.hand_geoms = frozenset(int(g) for g in range(m.ngeom) if (m.geom(g).name or "").startswith("hand_"))
        self.entries: list[FingerEntry] = []
        self.peak_hand_contact_n = 0.0
        self.outcomes: dict[int, FingerOutcome] = {}
        self.read_state()

    # ------------------------------------------------------------------ model
    def _mjcf(self) -> tuple[str, list[_Part]]:
        m, spec, mat = self.model, self.spec, self.material
        sk = m.skeleton()
        lat = m.hand.R[:, 0]
        parts: list[_Part] = []
        flexes: list[str] = []
        verts: list[F64] = []
        v0 = 0
        neg, pos = m.rim_half_widths_m(m.state.root_depth_m)
        specs: list[tuple[str, int, F64, F64, tuple[float, float], float, int, int, bool]] = [
            ("palm", -1, sk["c_1_1"], sk["c_1_2"], (neg, pos), spec.palm_half_height_m, spec.n_around_palm,
             spec.n_along_palm, False)]
        normals: list[F64 | None] = [m.hand.root.axis] + [None] * len(spec.fingers)
        for i in spec.fingers:
            r = m.finger_tubes[i].rest_radius_m + mat.thickness_m / 2.0
            specs.append((f"f{i}", i, sk[f"c_{i + 2}_1"], sk[f"c_{i + 2}_2"], (r, r), r, spec.n_around_finger,
                          spec.n_along_finger, True))
        for (name, finger, start, end, hw, hh, na, nl, cap), normal in zip(specs, normals, strict=True):
            v = tube_vertices(np.asarray(start, dtype=float), np.asarray(end, dtype=float), lat, hw, hh, na, nl, cap,
                              normal)
            tri = tube_triangles(na, nl, cap)
            edges = mesh_edges(tri)
            area = 0.5 * float(np.sum(np.linalg.norm(np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]]),
                                                     axis=1)))
            parts.append(_Part(name, finger, na, nl, v0, len(v), float(np.linalg.norm(end - start)), edges + v0))
            flexes.append(
                f'    <flexcomp name="{name}" type="direct" dim="2" radius="{mat.thickness_m / 2.0:.6g}" '
                f'mass="{mat.mass_per_area_kg_m2 * area:.6g}" point="{_fmt(v)}" element="{_fmt(tri)}" '
                f'rgba="0.9 0.85 0.3 1">\n'
                f'      <edge equality="true" solref="{mat.edge_timeconst_s} 1"/>\n'
                f'      <contact selfcollide="none" condim="3" contype="2" conaffinity="1" '
                f'friction="{mat.friction} 0.005 0.0001" solref="{mat.contact_timeconst_s} 1"/>\n'
                f'    </flexcomp>')
            verts.append(v)
            v0 += len(v)
        allv = np.concatenate(verts)
        geoms = "\n".join(
            f'    <geom name="{c.name}" type="capsule" fromto="{_fmt(c.base_array)} {_fmt(c.tip_array)}" '
            f'size="{c.radius_m:.6g}" contype="1" conaffinity="2" friction="{mat.friction:.6g} 0.005 0.0001" '
            f'rgba="0.85 0.65 0.55 1"/>'
            for c in glove_hand_capsules(m, spec.palm_ray_radius_m))
        grips, pinches = pinch_mjcf(self.arms, [f"{p.name}_{k}" for p in parts for k in range(p.n_vert)])
        eq: list[str] = []
        palm = parts[0]
        palm_v = allv[palm.vert0:palm.vert0 + palm.n_vert]
        for part in parts[1:]:
            for k in part.rim:
                j = int(np.argmin(np.linalg.norm(palm_v - allv[k], axis=1)))
                eq.append(f'    <connect body1="{part.name}_{k - part.vert0}" body2="palm_{j}" anchor="0 0 0" '
                          f'solref="{SEAM_TIMECONST_S} 1"/>')
        eq.append(pinches)
        xml = cloth_scene_mjcf("flex_glove", spec.timestep_s, 0.0, mat.impratio, [geoms, grips, *flexes], eq)
        return xml, parts

    # ------------------------------------------------------------------ PinchedCloth
    def pinch_candidates(self, arm: str, p_grip_m: F64) -> NDArray[np.int64]:
        """Every cloth vertex within ``FlexGloveSpec.pinch_radius_m`` of the grasp point."""
        dist = np.linalg.norm(self.mj_data.flexvert_xpos - p_grip_m, axis=1)
        return np.nonzero(dist <= self.spec.pinch_radius_m)[0].astype(np.int64)

    def describe_pinch(self, vertices: NDArray[np.int64]) -> str:
        parts = sorted({self._part_of(int(k)).name for k in vertices})
        return f"{len(vertices)} vertices of {', '.join(parts)}" if len(vertices) else "nothing in reach"

    def after_advance(self, t_s: float) -> None:
        _, normal = body_contacts(self.mj_model, self.mj_data, self.hand_geoms)
        self.peak_hand_contact_n = max(self.peak_hand_contact_n, normal)
        self.read_state(t_s)

    def divergence_where(self) -> str:
        return self._worst_part()

    def _worst_part(self) -> str:
        """The tube (or seam) of the most stretched edge, for a divergence's detail."""
        pos = self.mj_data.flexvert_xpos
        e = self.edges
        ratio = np.linalg.norm(pos[e[:, 0]] - pos[e[:, 1]], axis=1) / np.linalg.norm(
            self.rest[e[:, 0]] - self.rest[e[:, 1]], axis=1)
        k = int(np.nanargmax(np.where(np.isfinite(ratio), ratio, np.inf)))
        return f"the {self._part_of(int(e[k, 0])).name} tube (vertices {int(e[k, 0])}-{int(e[k, 1])})"

    def _part_of(self, k: int) -> _Part:
        return next(p for p in self.parts if p.vert0 <= k < p.vert0 + p.n_vert)

    # ------------------------------------------------------------------ read-out
    def finger_states(self) -> dict[int, FingerState]:
        """Each cloth glove finger's rim read from the cloth (see :class:`FingerState`)."""
        pos = self.mj_data.flexvert_xpos
        hand = self.model.hand
        out: dict[int, FingerState] = {}
        for p in self.parts[1:]:
            i = p.finger
            rim = pos[p.rim]
            c = rim.mean(axis=0)
            r = self.model.finger_tubes[i].rest_radius_m
            around: list[tuple[float, int]] = []
            for j, f in enumerate(hand.fingers):
                depth = float((c - f.tip_array) @ f.axis)
                if not (AROUND_DEPTH_M <= depth <= f.length_m):
                    continue
                axis_pt = f.tip_array + depth * f.axis
                if float(np.linalg.norm((c - axis_pt) - float((c - axis_pt) @ f.axis) * f.axis)) > 2.0 * r:
                    continue
                x, y, _ = _frame(f.axis, hand.R[:, 0])
                rel = rim - axis_pt
                if _winds_around_axis(np.stack([rel @ x, rel @ y], axis=1)):
                    around.append((depth, j))
            around.sort(reverse=True)
            contains = tuple(sorted(j for _, j in around[:2]))
            depth = around[0][0] if around else 0.0
            if contains and contains[0] != around[0][1]:
                depth = float((c - hand.fingers[contains[0]].tip_array) @ hand.fingers[contains[0]].axis)
            cap = pos[p.vert0 + p.n_vert - 1]  # the tip cap vertex
            out[i] = FingerState(contains, depth, finger_outcome(rim, cap, p.rest_length_m, hand.fingers[i],
                                                                 contains, i, r))
        return out

    def read_state(self, t_s: float = 0.0) -> None:
        """Set ``model.state`` from the cloth (see the module docstring); record fingertip entries."""
        m, pos = self.model, self.mj_data.flexvert_xpos
        st = m.state
        palm = self.parts[0]
        c11 = pos[palm.rim].mean(axis=0)
        c12 = pos[palm.far].mean(axis=0)
        axis = m.hand.root.axis
        st.root_depth_m = float(m.hand.root_coordinate(c11))
        d12 = c12 - c11
        st.fold_m = d12 - float(d12 @ axis) * axis
        for i, fs in self.finger_states().items():
            old = st.contains[i]
            p = self.parts[1 + self.spec.fingers.index(i)]
            c = pos[p.rim].mean(axis=0)
            st.contains[i] = fs.contains
            if fs.contains:
                st.finger_depth_m[i] = fs.depth_m
                st.free_offset_m[i] = np.zeros(3)
            else:
                f = m.hand.fingers[i]
                s = float(m.hand.root_coordinate(c))
                st.opening_root_m[i] = s
                tt, kk = m.tip_root_m[i], m.knuckle_root_m[i]
                frac = (s - tt) / max(kk - tt, 1e-9)
                st.free_offset_m[i] = c - (f.tip_array + frac * (f.base_array - f.tip_array))
            new = [j for j in fs.contains if j not in old]
            if new:
                changed = tuple(k for k in range(N_FINGERS) if k == i or any(j in st.contains[k] for j in new))
                self.entries.append(FingerEntry(i, new[0], changed, t_s))
                self.events.append((t_s, "garment_entry", f"glove finger {i} over hand finger {new[0]} (cloth)"))
            if self.outcomes.get(i) != fs.outcome and t_s > 0:
                self.events.append((t_s, "garment_finger", f"glove finger {i}: {fs.outcome}"))
            self.outcomes[i] = fs.outcome

    def opening_feature_m(self) -> F64 | None:
        """Centre (3,) [m] of the rim of the glove finger a gripper pinches (base-to-tip), or None."""
        for a in self.arms:
            names = {self._part_of(int(k)).name for k in self._pinched[a]}
            for p in self.parts[1:]:
                if p.name in names:
                    return self.mj_data.flexvert_xpos[p.rim].mean(axis=0).copy()
        return None

    def cloth_segment_names(self) -> list[str]:
        """Names of :meth:`cloth_segments` (fixed for this glove)."""
        return [f"cloth_{p.name}_{k}" for p in self.parts for k in range(p.n_along - 1 + (p.finger >= 0))]

    def cloth_segments(self) -> dict[str, tuple[F64, F64, float]]:
        """The cloth as capsules for an episode file: each tube from ring centroid to ring centroid (and a
        finger's last ring to its tip cap), radius the ring's mean distance from its centroid [m]."""
        pos = self.mj_data.flexvert_xpos
        out: dict[str, tuple[F64, F64, float]] = {}
        for p in self.parts:
            rings = [pos[p.vert0 + j * p.n_around: p.vert0 + (j + 1) * p.n_around] for j in range(p.n_along)]
            c = [r.mean(axis=0) for r in rings]
            rad = [float(np.mean(np.linalg.norm(r - cj, axis=1))) for r, cj in zip(rings, c, strict=True)]
            if p.finger >= 0:
                c.append(pos[p.vert0 + p.n_vert - 1])
                rad.append(0.5 * rad[-1])
            for k in range(len(c) - 1):
                out[f"cloth_{p.name}_{k}"] = (c[k].copy(), c[k + 1].copy(), 0.5 * (rad[k] + rad[k + 1]))
        return out


__all__ = ["FingerState", "FlexGloveCoupling", "FlexGloveSpec", "finger_outcome", "glove_hand_capsules",
           "tube_triangles", "tube_vertices"]

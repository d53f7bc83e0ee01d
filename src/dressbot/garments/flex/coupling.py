"""What every flex garment in a world trial shares: pinching grippers, the stepping loop, divergence checks.

:class:`PinchedCloth` is the part of a world-stepped flex garment (``GarmentCoupling`` of
``dressbot.sim.interfaces``) that does not depend on the garment: the garment's own MuJoCo model (cloth,
the person's static capsules, one mocap body ``grip_<arm>`` per gripper, and a disabled ``<connect>``
``pinch_<arm>_<k>`` from every cloth vertex ``k`` to every gripper, :func:`pinch_mjcf`) is compiled once;
after every world step :meth:`PinchedCloth.advance` moves each gripper's mocap body to the gripper's grasp
point linearly over the step's physics sub-steps (and, with :attr:`PinchedCloth.follow_orientation`, turns
it with the gripper), steps the cloth, checks it for divergence every :data:`CHECK_EVERY` physics steps
(``tube.divergence``: the trial then ends as ``diverged``), pinches the vertices a closing gripper takes
(:meth:`PinchedCloth.pinch_candidates`; held at their current offset by a stiff point constraint: dragged,
never teleported) and lets them go when it opens, and returns the force the fabric pulls each gripper with
(minus the sum of its pinches' constraint forces). A garment (``glove.FlexGloveCoupling``,
``shirt.FlexTShirtCoupling``) supplies its MJCF, which vertices a gripper takes, and what it reads from the
cloth after each step (:meth:`PinchedCloth.after_advance`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import SimulationDiverged
from dressbot.garments.flex.tube import GRASP_TIMECONST_S, divergence

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
#: physics steps between divergence checks
CHECK_EVERY = 10


class Gripper(Protocol):
    """What the coupling reads of a gripper (``dressbot.sim.interfaces.GripperState``)."""

    @property
    def p_world_m(self) -> F64: ...

    @property
    def R_world(self) -> F64: ...

    @property
    def closed(self) -> bool: ...


def pinch_mjcf(arms: Sequence[str], vertex_bodies: Sequence[str]) -> tuple[str, str]:
    """MJCF of the grippers: one mocap body ``grip_<arm>`` per arm (worldbody lines) and a disabled stiff
    ``<connect name="pinch_<arm>_<k>">`` from each cloth vertex body (``vertex_bodies[k]``, in
    ``flexvert_xpos`` order) to each gripper (equality lines)."""
    grips = "\n".join(f'    <body name="grip_{a}" mocap="true" pos="0 0 0"/>' for a in arms)
    eq = "\n".join(f'    <connect name="pinch_{a}_{k}" body1="{b}" body2="grip_{a}" anchor="0 0 0" active="false" '
                   f'solref="{GRASP_TIMECONST_S} 1"/>' for a in arms for k, b in enumerate(vertex_bodies))
    return grips, eq


def cloth_scene_mjcf(model: str, timestep_s: float, gravity_z_m_s2: float, impratio: float,
                     bodies: Sequence[str], equalities: Sequence[str]) -> str:
    """The MJCF document of a cloth scene: ``bodies`` (geoms, grippers, flexes) in the worldbody and
    ``equalities`` (seams, pinches), stepped with the implicit-fast integrator and elliptic friction cones."""
    body = "\n".join(bodies)
    eq = "\n".join(equalities)
    return f"""<mujoco model="{model}">
  <compiler angle="radian"/>
  <option timestep="{timestep_s}" integrator="implicitfast" gravity="0 0 {gravity_z_m_s2}" cone="elliptic"
          impratio="{impratio}"/>
  <worldbody>
{body}
  </worldbody>
  <equality>
{eq}
  </equality>
</mujoco>"""


def mesh_edges(triangles: I64) -> I64:
    """(m, 2) the unique edges (sorted vertex pairs) of a triangle mesh (n, 3)."""
    tri = np.asarray(triangles, dtype=np.int64)
    return np.unique(np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]]), axis=1), axis=0)


class PinchedCloth:
    """A compiled flex garment the world's grippers pinch and drag (see the module docstring).

    Args:
        xml: the garment's MJCF (with :func:`pinch_mjcf`'s grippers and pinches for ``arms``).
        arms: the grippers' names (the world's arm names).
        edges: (m, 2) the cloth's edges, for the divergence check (vertex indices of ``flexvert_xpos``).
        name: the garment's name in messages ("flex glove").
        p_world_frame, R_world_frame: where the model's frame sits in the world (gripper states are mapped
            into it, forces back); default: the world frame.
    """

    #: the grippers' mocap bodies turn with the grippers (False: they keep the world orientation)
    follow_orientation = False

    def __init__(self, xml: str, arms: tuple[str, ...], edges: I64, name: str,
                 p_world_frame: F64 | None = None, R_world_frame: F64 | None = None) -> None:
        self.xml = xml
        self.arms = tuple(arms)
        self.name = name
        self.mj_model = mujoco.MjModel.from_xml_string(xml)
        self.mj_data = mujoco.MjData(self.mj_model)
        mujoco.mj_forward(self.mj_model, self.mj_data)
        self.rest = self.mj_data.flexvert_xpos.copy()
        self.edges = np.asarray(edges, dtype=np.int64)
        self._p = np.zeros(3) if p_world_frame is None else np.asarray(p_world_frame, dtype=float).reshape(3)
        self._R = np.eye(3) if R_world_frame is None else np.asarray(R_world_frame, dtype=float).reshape(3, 3)
        m = self.mj_model
        self._pinch_eq = {a: np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"pinch_{a}_{k}")
                                       for k in range(len(self.rest))]) for a in self.arms}
        self._mocap = {a: int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"grip_{a}")])
                       for a in self.arms}
        self._closed: dict[str, bool] = {}
        self._pinched: dict[str, I64] = {a: np.zeros(0, dtype=np.int64) for a in self.arms}
        self._prev: dict[str, tuple[F64, F64]] = {}
        self._steps = 0
        #: divergence detail ("" while the cloth is sound)
        self.diverged = ""
        self.events: list[tuple[float, str, str]] = []
        #: wall time spent stepping the cloth [s] and the simulated time it covered [s]
        self.wall_s = 0.0
        self.sim_s = 0.0

    # ------------------------------------------------------------------ what a garment supplies
    def pinch_candidates(self, arm: str, p_grip_m: F64) -> I64:
        """The cloth vertices gripper ``arm`` (grasp point ``p_grip_m`` (3,), model frame) takes as it closes."""
        raise NotImplementedError

    def after_advance(self, t_s: float) -> None:
        """Read the garment's state from the cloth after a world step (default: nothing)."""

    def divergence_where(self) -> str:
        """Where the cloth diverged, appended to the detail (default: nothing)."""
        return ""

    # ------------------------------------------------------------------ GarmentCoupling
    @property
    def n_vertices(self) -> int:
        return int(len(self.rest))

    def vertices_world(self) -> F64:
        """(n, 3) the cloth's vertices now [m], world frame."""
        return self.mj_data.flexvert_xpos @ self._R.T + self._p

    def holds(self, arm: str) -> bool:
        return bool(self._pinched.get(arm, np.zeros(0)).size)

    def pinched(self, arm: str) -> I64:
        """The vertices gripper ``arm`` holds now."""
        return self._pinched[arm]

    def _local(self, g: Gripper) -> tuple[F64, F64]:
        R = np.asarray(g.R_world, dtype=float) if self.follow_orientation else self._R
        return self._R.T @ (np.asarray(g.p_world_m, dtype=float) - self._p), self._R.T @ R

    def _set_mocap(self, arm: str, p: F64, R: F64) -> None:
        d = self.mj_data
        i = self._mocap[arm]
        d.mocap_pos[i] = p
        if self.follow_orientation:
            mujoco.mju_mat2Quat(d.mocap_quat[i], np.ascontiguousarray(R).ravel())

    def advance(self, t_s: float, dt_s: float, grippers: Mapping[str, Gripper]) -> dict[str, F64]:
        m, d = self.mj_model, self.mj_data
        forces = {a: np.zeros(3) for a in grippers}
        if self.diverged:
            raise SimulationDiverged(f"{self.name}: {self.diverged}")
        now = {a: self._local(g) for a, g in grippers.items() if a in self._mocap}
        for a, pose in now.items():
            self._prev.setdefault(a, (pose[0].copy(), pose[1].copy()))
        n = int(round(dt_s / m.opt.timestep))
        t0 = time.perf_counter()
        for k in range(n):
            f = (k + 1) / n
            for a, (p, R) in now.items():
                p0, R0 = self._prev[a]
                if self.follow_orientation:  # the rotation interpolated and re-orthonormalised (small steps)
                    u, _, vt = np.linalg.svd(R0 + f * (R - R0))
                    R = u @ vt
                self._set_mocap(a, p0 + f * (p - p0), R)
            mujoco.mj_step(m, d)
            self._steps += 1
            if self._steps % CHECK_EVERY == 0 or k == n - 1:
                detail = divergence(d.flexvert_xpos, self.rest, self.edges)
                if detail:
                    where = self.divergence_where()
                    self.diverged = f"t={t_s:.3f} s: {detail}" + (f" in {where}" if where else "")
                    self.events.append((t_s, "garment_diverged", self.diverged))
                    raise SimulationDiverged(f"{self.name}: {self.diverged}")
        if n == 0:
            for a, (p, R) in now.items():
                self._set_mocap(a, p, R)
            mujoco.mj_forward(m, d)
        self.wall_s += time.perf_counter() - t0
        self.sim_s += n * m.opt.timestep
        self._prev = {a: (p.copy(), R.copy()) for a, (p, R) in now.items()}
        for a, g in grippers.items():
            if a not in self._mocap:
                continue
            was = self._closed.get(a, False)
            if g.closed and not was:
                self.pinch(a, t_s)
            elif not g.closed and was:
                self.release(a)
            self._closed[a] = bool(g.closed)
        for a in self.arms:
            if a in forces and self._pinched[a].size:
                forces[a] = self._R @ self.grip_force(a)
        self.after_advance(t_s)
        return forces

    def pinch(self, arm: str, t_s: float) -> None:
        """Gripper ``arm`` closes: hold its :meth:`pinch_candidates` (not held by another gripper) at their
        offsets from it now."""
        m, d = self.mj_model, self.mj_data
        i = self._mocap[arm]
        p = d.mocap_pos[i].copy()
        r9 = np.zeros(9)
        mujoco.mju_quat2Mat(r9, d.mocap_quat[i])
        R = r9.reshape(3, 3)
        pos = d.flexvert_xpos
        near = np.asarray(self.pinch_candidates(arm, p), dtype=np.int64)
        taken = np.concatenate([self._pinched[a] for a in self.arms if a != arm] or [np.zeros(0, dtype=np.int64)])
        near = np.setdiff1d(near, taken)
        for k in near:
            e = self._pinch_eq[arm][k]
            m.eq_data[e, 0:3] = 0.0
            m.eq_data[e, 3:6] = R.T @ (pos[k] - p)  # anchor in the gripper body's frame
            d.eq_active[e] = 1
        self._pinched[arm] = near.astype(np.int64)
        self.events.append((t_s, "garment_grasp", f"{arm}: {self.describe_pinch(near)}"))

    def describe_pinch(self, vertices: I64) -> str:
        """What a pinch took, for its event."""
        return f"{len(vertices)} vertices" if len(vertices) else "nothing in reach"

    def release(self, arm: str) -> None:
        """Gripper ``arm`` opens (or the fabric slips out): its pinches let go."""
        for k in self._pinched[arm]:
            self.mj_data.eq_active[self._pinch_eq[arm][k]] = 0
        self._pinched[arm] = np.zeros(0, dtype=np.int64)

    def grip_force(self, arm: str) -> F64:
        """Force (3,) [N], model frame, the cloth pulls gripper ``arm`` with: minus the sum of its pinches'
        forces on the vertices (``tube.grasp_force``'s convention)."""
        d = self.mj_data
        nefc = d.nefc
        eq_rows = d.efc_type[:nefc] == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        ids = np.zeros(self.mj_model.neq, dtype=bool)
        ids[self._pinch_eq[arm][self._pinched[arm]]] = True
        rows = eq_rows & ids[np.where(eq_rows, d.efc_id[:nefc], 0)]
        f = d.efc_force[:nefc][rows]
        return -f.reshape(-1, 3).sum(axis=0) if f.size else np.zeros(3)

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time of the cloth's stepping so far."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("inf")


__all__ = ["CHECK_EVERY", "Gripper", "PinchedCloth", "cloth_scene_mjcf", "mesh_edges", "pinch_mjcf"]

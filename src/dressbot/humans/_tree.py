"""A small kinematic tree shared by every human model: one description, two outputs.

The same list of :class:`Link` objects gives (a) a vectorised Python forward kinematics and (b) the MJCF
``<body>`` text, so that the Python positions of the sites equal the MuJoCo ``site_xpos`` of the same
joint vector by construction (and the tests check it against ``mujoco`` itself).

Kinematics of one link (MuJoCo's rule for joints placed at the body origin):
``T_world_link = T_world_parent @ T(p_parent_link, R_parent_link) @ J_1(q_1) @ J_2(q_2) ...`` where a
hinge ``J`` rotates about its axis given in the link frame (after the previous joints of the link) and a
slide translates along it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pytransform3d.batch_rotations as pb
from numpy.typing import ArrayLike, NDArray

from dressbot.core.collision import PERSON_CONAFFINITY, PERSON_CONTYPE, PROP_CONAFFINITY, PROP_CONTYPE
from dressbot.core.errors import InputError
from dressbot.core.transforms import quat_from_matrix
from dressbot.humans.body_regions import PROP_CONTACT, SKIN_CONTACT, region_of_part

F64 = NDArray[np.float64]
Vec3 = tuple[float, float, float]
RGBA = tuple[float, float, float, float]

SITE_GROUP = 5  # not drawn by default renderers (groups 0-2), so cameras never see the sites


@dataclass(frozen=True)
class Joint:
    """One joint degree of freedom of a link, located at the link origin.

    Attributes:
        name: joint name without the model prefix.
        axis: unit axis in the link frame (after the link's earlier joints).
        range_rad: (lower, upper) limits [rad] for hinges, [m] for slides.
        kind: ``"hinge"`` or ``"slide"``.
    """

    name: str
    axis: Vec3
    range_rad: tuple[float, float]
    kind: Literal["hinge", "slide"] = "hinge"


@dataclass(frozen=True)
class Geom:
    """A visual/collision primitive in the link frame.

    Capsules and cylinders go ``from_`` -> ``to`` with ``size = (radius,)``; spheres sit at ``from_`` with
    ``size = (radius,)``; boxes are centred at ``from_`` with half sizes ``size = (hx, hy, hz)`` and
    optional orientation ``quat`` (w, x, y, z).
    """

    name: str
    kind: Literal["capsule", "sphere", "box", "cylinder"]
    size: tuple[float, ...]
    from_: Vec3
    to: Vec3 | None = None
    rgba: RGBA = (0.87, 0.74, 0.62, 1.0)
    quat: tuple[float, float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class Link:
    """One rigid link (a MuJoCo body) of a human model.

    Attributes:
        name: link name without the model prefix.
        parent: parent link name, ``None`` for the root (placed in the world frame).
        p_parent_link: (3,) origin of the link in the parent frame [m].
        R_parent_link: (3, 3) orientation of the link in the parent frame at zero joint values.
        joints: joints at the link origin, applied in order.
        geoms: primitives drawn with the link.
        sites: named points in the link frame [m] (landmarks, joint centres).
    """

    name: str
    parent: str | None
    p_parent_link: F64
    R_parent_link: F64 = field(default_factory=lambda: np.eye(3))
    joints: tuple[Joint, ...] = ()
    geoms: tuple[Geom, ...] = ()
    sites: Mapping[str, Vec3] = field(default_factory=dict)


def _fmt(values: Sequence[float] | F64) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _axis_angle_matrices(axis: F64, angles: F64) -> F64:
    """(n,) angles [rad] about one unit ``axis`` (3,) -> (n, 3, 3) rotation matrices (pytransform3d)."""
    n = angles.shape[0]
    return np.asarray(pb.matrices_from_compact_axis_angles(axes=np.broadcast_to(axis, (n, 3)), angles=angles),
                      dtype=np.float64)


def _axis_angle_matrix(axis: F64, angle: float) -> F64:
    """One rotation matrix (3, 3) of ``angle`` [rad] about the unit ``axis`` (3,) (Rodrigues' formula).

    Plain math on purpose: single-pose forward kinematics calls it once per joint, and pytransform3d's
    ``matrix_from_axis_angle`` (which validates and renormalises its input) made the upper body's
    single-pose FK slower (it validates and renormalises its input: 16 -> 23 us per call). Checked against
    it in ``tests/humans/test_tree.py``.
    """
    x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return np.array([
        [c + t * x * x, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, c + t * y * y, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, c + t * z * z],
    ])


_CYCLIC = ((1, 2), (2, 0), (0, 1))


def _rotate_about_principal(R: F64, axis: int, angles: F64) -> F64:
    """``R @ Rot(e_axis, angle)`` for a batch: R (n, 3, 3), angles (n,) -> (n, 3, 3), two column updates."""
    j, k = _CYCLIC[axis]
    c = np.cos(angles)[:, None]
    s = np.sin(angles)[:, None]
    out = R.copy()
    Rj, Rk = R[:, :, j], R[:, :, k]
    out[:, :, j] = c * Rj + s * Rk
    out[:, :, k] = c * Rk - s * Rj
    return out


def _principal_matrix(axis: int, angle: float) -> F64:
    """Rotation about ``e_axis`` by ``angle`` [rad] as a (3, 3) matrix (``core.transforms.rot_x/y/z``).

    Plain math on purpose: single-pose forward kinematics calls it once per joint, and through
    pytransform3d's ``active_matrix_from_angle`` (numpy trigonometry on scalars) the upper body's
    single-pose FK took 8-25 % more CPU time (114 -> 125-144 us, measured in one process beside the
    previous version). Checked against ``core.transforms.rot_x/y/z`` in ``tests/humans/test_tree.py``.
    """
    c, s = math.cos(angle), math.sin(angle)
    if axis == 0:
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == 1:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class KinematicTree:
    """Forward kinematics and MJCF export of a tree of :class:`Link` objects.

    Args:
        links: links in topological order (every parent before its children); exactly one root.
        prefix: name prefix of every MJCF body, joint, geom and site (e.g. ``"ub_"``).
    """

    def __init__(self, links: Sequence[Link], prefix: str) -> None:
        index: dict[str, int] = {}
        for i, link in enumerate(links):
            if link.name in index:
                raise InputError(f"links: duplicate link name {link.name!r}")
            if (link.parent is None) != (i == 0):
                raise InputError("links: the first link must be the only root (parent=None)")
            if link.parent is not None and link.parent not in index:
                raise InputError(f"links: parent {link.parent!r} of {link.name!r} is not defined before it")
            index[link.name] = i
        self.links: tuple[Link, ...] = tuple(links)
        self.prefix = prefix
        self._index = index
        self._parent_index = [-1 if lk.parent is None else index[lk.parent] for lk in self.links]
        self.joints: tuple[Joint, ...] = tuple(j for lk in self.links for j in lk.joints)
        self.joint_names: tuple[str, ...] = tuple(j.name for j in self.joints)
        if len(set(self.joint_names)) != len(self.joint_names):
            raise InputError("links: duplicate joint names")
        self.site_names: tuple[str, ...] = tuple(s for lk in self.links for s in lk.sites)
        if len(set(self.site_names)) != len(self.site_names):
            raise InputError("links: duplicate site names")
        self._site_link = np.array([i for i, lk in enumerate(self.links) for _ in lk.sites], dtype=int)
        self._site_local = np.array([p for lk in self.links for p in lk.sites.values()], dtype=float).reshape(-1, 3)
        self._site_row = {name: k for k, name in enumerate(self.site_names)}
        self._rest: dict[str, float] = {}
        self._cache: tuple[bytes, F64, F64] | None = None
        self._R_fix = [np.asarray(lk.R_parent_link, dtype=float) for lk in self.links]
        self._p_fix = [np.asarray(lk.p_parent_link, dtype=float) for lk in self.links]
        self._collisions = True
        self._axes = [np.asarray(j.axis, dtype=float) / np.linalg.norm(j.axis) for j in self.joints]
        # Hinges about +-x, +-y, +-z take a fast column-rotation path: (axis index, sign) or None.
        self._principal: list[tuple[int, float] | None] = []
        for ax in self._axes:
            i = int(np.argmax(np.abs(ax)))
            self._principal.append((i, float(np.sign(ax[i]))) if abs(abs(ax[i]) - 1.0) < 1e-15 else None)

    # ------------------------------------------------------------------ kinematics
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def joint_ranges(self) -> F64:
        """(n_joints, 2) lower/upper limits [rad] (slides [m])."""
        return np.array([j.range_rad for j in self.joints], dtype=float).reshape(-1, 2)

    def _as_batch(self, q: ArrayLike | None) -> tuple[F64, bool]:
        if q is None:
            return np.zeros((1, self.n_joints)), True
        arr = np.asarray(q, dtype=float)
        single = arr.ndim == 1
        arr = np.atleast_2d(arr)
        if arr.ndim != 2 or arr.shape[1] != self.n_joints:
            raise InputError(f"q: expected shape ({self.n_joints},) or (n, {self.n_joints}), got {np.shape(q)}")
        return arr, single

    def link_poses(self, q: ArrayLike | None = None) -> tuple[F64, F64]:
        """World poses of all links.

        Args:
            q: joint vector (n_joints,) or batch (n, n_joints) in ``joint_names`` order; ``None`` = zeros.

        Returns:
            ``(R, p)`` with shapes (n, n_links, 3, 3) and (n, n_links, 3) (n = 1 for a single vector);
            read-only arrays (the last single-pose result is cached, as models query one pose repeatedly).
        """
        qb, _ = self._as_batch(q)
        key = qb.tobytes() if qb.shape[0] == 1 else None
        if key is not None and self._cache is not None and self._cache[0] == key:
            return self._cache[1], self._cache[2]
        if key is not None:
            R, p = self._link_poses_single(qb[0])
        else:
            R, p = self._link_poses_batch(qb)
        R.flags.writeable = False
        p.flags.writeable = False
        if key is not None:
            self._cache = (key, R, p)
        return R, p

    def _link_poses_single(self, q: F64) -> tuple[F64, F64]:
        """One pose with 3x3 arithmetic (less numpy overhead than a batch of one)."""
        n_links = len(self.links)
        R = np.empty((1, n_links, 3, 3))
        p = np.empty((1, n_links, 3))
        qs = q.tolist()
        k = 0
        for i, link in enumerate(self.links):
            R_fix, p_fix = self._R_fix[i], self._p_fix[i]
            pi = self._parent_index[i]
            if pi < 0:
                Ri, pos = R_fix, p_fix
            else:
                Rp = R[0, pi]
                Ri = Rp @ R_fix
                pos = p[0, pi] + Rp @ p_fix
            for joint in link.joints:
                principal = self._principal[k]
                if joint.kind == "slide":
                    pos = pos + (Ri @ self._axes[k]) * qs[k]
                elif principal is None:
                    Ri = Ri @ _axis_angle_matrix(self._axes[k], qs[k])
                else:
                    Ri = Ri @ _principal_matrix(principal[0], principal[1] * qs[k])
                k += 1
            R[0, i] = Ri
            p[0, i] = pos
        return R, p

    def _link_poses_batch(self, qb: F64) -> tuple[F64, F64]:
        n = qb.shape[0]
        n_links = len(self.links)
        R = np.empty((n, n_links, 3, 3))
        p = np.empty((n, n_links, 3))
        k = 0
        for i, link in enumerate(self.links):
            R_fix, p_fix = self._R_fix[i], self._p_fix[i]
            pi = self._parent_index[i]
            if pi < 0:
                Ri = np.broadcast_to(R_fix, (n, 3, 3)).copy()
                pi_pos = np.broadcast_to(p_fix, (n, 3)).copy()
            else:
                Ri = R[:, pi] @ R_fix
                pi_pos = p[:, pi] + R[:, pi] @ p_fix
            for joint in link.joints:
                axis = self._axes[k]
                if joint.kind == "hinge":
                    principal = self._principal[k]
                    if principal is None:
                        Ri = Ri @ _axis_angle_matrices(axis, qb[:, k])
                    else:
                        Ri = _rotate_about_principal(Ri, principal[0], principal[1] * qb[:, k])
                else:
                    pi_pos = pi_pos + (Ri @ axis) * qb[:, k, None]
                k += 1
            R[:, i] = Ri
            p[:, i] = pi_pos
        return R, p

    def site_positions(self, q: ArrayLike | None = None) -> dict[str, F64]:
        """World positions [m] of all sites: (3,) each for a single q, (n, 3) for a batch."""
        pts = self.site_array(q)
        _, single = self._as_batch(q)
        if single:
            return {name: pts[0, k] for k, name in enumerate(self.site_names)}
        return {name: pts[:, k] for k, name in enumerate(self.site_names)}

    def site_array(self, q: ArrayLike | None = None) -> F64:
        """(n, n_sites, 3) world positions of the sites in ``site_names`` order [m]."""
        R, p = self.link_poses(q)
        Rl = R[:, self._site_link]
        return p[:, self._site_link] + np.einsum("nsij,sj->nsi", Rl, self._site_local)

    def link_index(self, name: str) -> int:
        """Index of a link in :meth:`link_poses`."""
        if name not in self._index:
            raise InputError(f"link: {name!r} is not one of {', '.join(self._index)}")
        return self._index[name]

    def site_index(self, name: str) -> int:
        """Column of a site in :meth:`site_array`."""
        if name not in self._site_row:
            raise InputError(f"site: {name!r} is not one of {', '.join(self.site_names)}")
        return self._site_row[name]

    # ------------------------------------------------------------------ MJCF
    def mjcf(
        self,
        joint_damping: float = 5.0,
        gravcomp: bool = True,
        rest_q: ArrayLike | None = None,
        collisions: bool = True,
    ) -> str:
        """MJCF ``<body>`` text of the whole tree (root body placed in the world frame).

        Args:
            joint_damping: damping of every joint [N m s/rad]; people are posed kinematically.
            gravcomp: add ``gravcomp="1"`` to every body so a posed person does not sag under gravity.
            rest_q: (n_joints,) pose the compiled model starts in (MuJoCo ``qpos0``), emitted as joint
                ``ref`` values with the body frames drawn in that pose. Only the first joint of a link may
                have a non-zero rest value (MuJoCo applies ``q - ref`` per joint in sequence). Joint
                values stay absolute: ``qpos`` = the Python ``q``.
            collisions: if False, the geoms are visual only (contype = conaffinity = 0); if True the
                person's geoms collide with the robot only, with the skin contact parameters, and the props
                (stands, chair) with the robot only, as rigid bodies (``humans.body_regions``).

        Returns:
            One ``<body>...</body>`` element (for ``SceneBuilder.add_body_xml``). Names carry ``prefix``.
        """
        children: dict[int, list[int]] = {i: [] for i in range(len(self.links))}
        for i, pi in enumerate(self._parent_index):
            if pi >= 0:
                children[pi].append(i)
        rest = np.zeros(self.n_joints) if rest_q is None else np.asarray(rest_q, dtype=float).reshape(-1)
        if rest.shape != (self.n_joints,):
            raise InputError(f"rest_q: expected shape ({self.n_joints},), got {rest.shape}")
        self._rest = {j.name: float(v) for j, v in zip(self.joints, rest, strict=True)}
        self._collisions = collisions
        out: list[str] = []
        self._emit(0, children, out, 0, joint_damping, gravcomp)
        return "\n".join(out)

    def _emit(
        self,
        i: int,
        children: dict[int, list[int]],
        out: list[str],
        depth: int,
        damping: float,
        gravcomp: bool,
    ) -> None:
        link = self.links[i]
        pre = self.prefix
        ind = "  " * depth
        R_xml = np.asarray(link.R_parent_link, dtype=float)
        p_xml = np.asarray(link.p_parent_link, dtype=float)
        for k, j in enumerate(link.joints):
            r = self._rest[j.name]
            if r == 0.0:
                continue
            if k > 0:
                raise InputError(f"rest_q: joint {j.name!r} is not the first of link {link.name!r}; its rest must be 0")
            axis = np.asarray(j.axis, dtype=float) / np.linalg.norm(j.axis)
            if j.kind == "hinge":
                R_xml = R_xml @ _axis_angle_matrix(axis, r)
            else:
                p_xml = p_xml + R_xml @ axis * r
        quat = quat_from_matrix(R_xml)
        gc = ' gravcomp="1"' if gravcomp else ""
        out.append(f'{ind}<body name="{pre}{link.name}" pos="{_fmt(p_xml)}" quat="{_fmt(quat)}"{gc}>')
        for j in link.joints:
            ref = self._rest[j.name]
            ref_attr = f' ref="{ref:.12g}"' if ref != 0.0 else ""
            out.append(
                f'{ind}  <joint name="{pre}{j.name}" type="{j.kind}" axis="{_fmt(j.axis)}" limited="true" '
                f'range="{_fmt(j.range_rad)}"{ref_attr} damping="{damping:g}" armature="0.01"/>'
            )
        for g in link.geoms:
            if not self._collisions:
                contact = 'contype="0" conaffinity="0"'
            elif region_of_part(g.name) is None:
                contact = f'contype="{PROP_CONTYPE}" conaffinity="{PROP_CONAFFINITY}" {PROP_CONTACT.mjcf_attributes()}'
            else:
                contact = (f'contype="{PERSON_CONTYPE}" conaffinity="{PERSON_CONAFFINITY}" '
                           f'{SKIN_CONTACT.mjcf_attributes()}')
            common = f'name="{pre}{g.name}" type="{g.kind}" rgba="{_fmt(g.rgba)}" {contact} group="1"'
            if g.kind in ("capsule", "cylinder"):
                if g.to is None:
                    raise InputError(f"geom {g.name!r}: a {g.kind} needs both end points")
                out.append(f'{ind}  <geom {common} size="{_fmt(g.size)}" fromto="{_fmt((*g.from_, *g.to))}"/>')
            elif g.kind == "sphere":
                out.append(f'{ind}  <geom {common} size="{_fmt(g.size)}" pos="{_fmt(g.from_)}"/>')
            else:
                q = "" if g.quat is None else f' quat="{_fmt(g.quat)}"'
                out.append(f'{ind}  <geom {common} size="{_fmt(g.size)}" pos="{_fmt(g.from_)}"{q}/>')
        for name, pos in link.sites.items():
            out.append(
                f'{ind}  <site name="{pre}{name}" pos="{_fmt(pos)}" size="0.006" group="{SITE_GROUP}" rgba="1 0 0 1"/>'
            )
        for c in children[i]:
            self._emit(c, children, out, depth + 1, damping, gravcomp)
        out.append(f"{ind}</body>")


def capsule_geom(name: str, a: ArrayLike, b: ArrayLike, radius_m: float, rgba: RGBA) -> Geom:
    """Capsule ``Geom`` from point ``a`` to ``b`` (link frame) [m]."""
    pa = tuple(float(v) for v in np.asarray(a, dtype=float))
    pb = tuple(float(v) for v in np.asarray(b, dtype=float))
    return Geom(name, "capsule", (float(radius_m),), pa, pb, rgba)  # type: ignore[arg-type]


def wrap_mujoco(body_xml: str, extra_worldbody: str = "") -> str:
    """A minimal stand-alone MJCF document holding ``body_xml`` (for tests and quick viewing)."""
    return (
        '<mujoco model="dressbot_human">\n  <compiler angle="radian"/>\n  <worldbody>\n'
        f"{extra_worldbody}{body_xml}\n  </worldbody>\n</mujoco>\n"
    )

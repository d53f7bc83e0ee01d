"""Task tree, ``conditions_check`` and Algorithm 1 of seed 000 (§III-A to §III-C).

The tree ``T`` holds one node per component with value ``l_i = <c_i1, c_i2, b_i1, b_i2>``; the root
(depth 0) is the wrist opening, the five fingers are depth 1. :func:`conditions_check` returns the one
primitive applicable to a component (or None) from three observed conditions, exactly as §III-C states:

* Pulling: the opening is around its target body component, the garment is not caught, and no lower
  component is misplaced in a different opening;
* Angle alignment: the opening is around its target and the garment is caught and folded;
* Base-to-tip: the opening is not around its target.

"Around" is the intersection of the opening's 2-D projection with the target's projection, "caught" an
end-effector force above 5 N, "folded" the garment/body angle above a threshold. One interpretation is
needed for Algorithm 1 to terminate ("all components aligned"): pulling is not applicable to a component
whose base already lies at its goal (``|c_i1 - b_i1| <= tol``); this is written down in ``docs/glove.md``.

:func:`select_action` is Algorithm 1: depths in ascending order; one valid action is returned, none moves
to the next depth, several are ranked by the alignment function ``F`` (the length of the obstacle-free
image-space path from the opening to the target tip) and the argmax is returned. ``None`` means that no
action is valid at any depth: the task is complete (by the algorithm's own criterion).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from dressbot.tasks.glove.config import ConditionsConfig

F64 = NDArray[np.float64]


class Primitive(StrEnum):
    """The dressing action primitives of §III-B."""

    PULLING = "pulling"
    ANGLE_ALIGNMENT = "angle_alignment"
    BASE_TO_TIP = "base_to_tip"


@dataclass(frozen=True)
class Component:
    """One node of the tree T: ``l_i = <c_i1, c_i2, b_i1, b_i2>`` and what may be applied to it.

    Attributes:
        name: ``"wrist"`` or a finger name.
        index: 0 for the root, 1..5 for thumb..little.
        depth: depth in T (0 root, 1 fingers).
        c1, c2: (3,) garment opening base centre and tip [m].
        b1, b2: (3,) body component base (goal of c1) and tip (insertion point) [m].
        allowed: primitives the task allows on this component (§III-B: root pulling + angle alignment,
            fingers base-to-tip).
    """

    name: str
    index: int
    depth: int
    c1: F64
    c2: F64
    b1: F64
    b2: F64
    allowed: tuple[Primitive, ...]


@dataclass(frozen=True)
class Conditions:
    """Observed conditions of one component (from perception and the force estimate).

    Attributes:
        around: the opening's projection intersects its target body component's projection.
        misplaced: the opening is around a body component that is not its target.
        angle_rad: angle between the garment and the body component [rad].
    """

    around: bool
    misplaced: bool
    angle_rad: float


@dataclass(frozen=True)
class Observation:
    """What the decision process sees: the tree, each component's conditions, the end-effector force.

    Attributes:
        components: the nodes of T.
        conditions: per component name.
        ee_force_n: largest estimated end-effector force magnitude over both arms [N].
    """

    components: tuple[Component, ...]
    conditions: dict[str, Conditions]
    ee_force_n: float

    def at_depth(self, depth: int) -> list[Component]:
        """L(depth): the components of T at ``depth``."""
        return [c for c in self.components if c.depth == depth]

    @property
    def max_depth(self) -> int:
        return 1 + max(c.depth for c in self.components)

    def lower(self, comp: Component) -> list[Component]:
        """Components of lower hierarchy (deeper in T) than ``comp``."""
        return [c for c in self.components if c.depth > comp.depth]


def conditions_check(comp: Component, obs: Observation, cfg: ConditionsConfig) -> Primitive | None:
    """The primitive applicable to ``comp`` in ``obs`` (at most one), or None (seed 000 §III-C)."""
    cond = obs.conditions[comp.name]
    caught = obs.ee_force_n > cfg.caught_force_n
    folded = cond.angle_rad > math.radians(cfg.folded_angle_deg)
    aligned = float(np.linalg.norm(comp.c1 - comp.b1)) <= cfg.aligned_tol_m
    if Primitive.PULLING in comp.allowed and cond.around and not caught and not aligned:
        if not any(obs.conditions[low.name].misplaced for low in obs.lower(comp)):
            return Primitive.PULLING
    if Primitive.ANGLE_ALIGNMENT in comp.allowed and cond.around and caught and folded:
        return Primitive.ANGLE_ALIGNMENT
    if Primitive.BASE_TO_TIP in comp.allowed and not cond.around:
        return Primitive.BASE_TO_TIP
    return None


@dataclass(frozen=True)
class Selection:
    """Output of Algorithm 1: the action, the component, and why (for logs and reports).

    Attributes:
        primitive: the chosen primitive ``a``.
        component: the chosen component ``l``.
        candidates: all valid ``<a.d, l.d>`` at the chosen depth with their alignment value (NaN when not
            needed, i.e. a single candidate).
        depth: depth at which the choice was made.
    """

    primitive: Primitive
    component: Component
    candidates: tuple[tuple[Primitive, str, float], ...]
    depth: int

    def reason(self) -> str:
        if len(self.candidates) == 1:
            return f"only valid action at depth {self.depth}"
        ranked = ", ".join(f"{n}: F={v:.0f}px" for _, n, v in self.candidates)
        return f"largest misalignment F among {ranked}"


AlignmentFn = Callable[[Primitive, Component], float]


def select_action(obs: Observation, cfg: ConditionsConfig, alignment: AlignmentFn) -> Selection | None:
    """Algorithm 1 (multi-component action primitive selection).

    Args:
        obs: the tree and its observed conditions.
        cfg: thresholds of ``conditions_check``.
        alignment: ``F(a, l)``, the misalignment value of a candidate; only called when several actions
            are valid at one depth.

    Returns:
        The selection, or None when no action is valid at any depth (task complete).
    """
    depth = 0
    while depth < obs.max_depth:
        V: list[tuple[Primitive, Component]] = []
        for comp in obs.at_depth(depth):
            a = conditions_check(comp, obs, cfg)
            if a is not None:
                V.append((a, comp))
        if len(V) == 1:
            a, comp = V[0]
            return Selection(a, comp, ((a, comp.name, float("nan")),), depth)
        if not V:
            depth += 1
            continue
        scored = [(a, c, float(alignment(a, c))) for a, c in V]
        best = max(range(len(scored)), key=lambda k: (scored[k][2], -k))
        a, comp, _ = scored[best]
        return Selection(a, comp, tuple((x, c.name, v) for x, c, v in scored), depth)
    return None


def tree_components(
    skeleton: dict[str, F64],
    targets_base: Sequence[F64],
    targets_tip: Sequence[F64],
    names: Sequence[str],
) -> tuple[Component, ...]:
    """Build T for the glove from the perceived skeleton and the hand's components.

    Args:
        skeleton: ``c_1_1, c_1_2, c_<k>_1, c_<k>_2`` (k = 2..6) [m].
        targets_base: six b_i1 (wrist, then the finger bases) (3,) [m].
        targets_tip: six b_i2 (root tip, then the fingertips) (3,) [m].
        names: six component names (``"wrist"`` first).
    """
    comps = []
    for k in range(6):
        allowed = (Primitive.PULLING, Primitive.ANGLE_ALIGNMENT) if k == 0 else (Primitive.BASE_TO_TIP,)
        comps.append(Component(names[k], k, 0 if k == 0 else 1, skeleton[f"c_{k + 1}_1"],
                               skeleton[f"c_{k + 1}_2"], np.asarray(targets_base[k], dtype=float),
                               np.asarray(targets_tip[k], dtype=float), allowed))
    return tuple(comps)

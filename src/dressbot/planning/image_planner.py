"""Image-space path planning for an opening object (seed 000 §III-D, base-to-tip primitive).

The feature ``xi`` (middle of a glove finger's opening) is planned in the 2-D image. Because a point
does not carry the opening's geometry, the planned object is the pair of unconnected points
``xi + offset`` and ``xi - offset``; the planner's validity check tests both against the hand's
silhouette (the paper's "for simplicity we alter the planner's collision check step").

The paper uses a bidirectional RRT*. The default planner, ``"BiRRTstar"``
(:mod:`dressbot.planning.birrt_star`), is one: compiled, over a clearance field of the mask
(:mod:`dressbot.planning.clearance`), so that states and motions are validated by clearance bounds,
not by a Python call per state. OMPL's AORRTC, RRTstar, InformedRRTstar and RRTConnect stay
selectable (validity through Python callbacks, motions stepped every half pixel). Planning stops after
a fixed number of planner iterations (not wall time), so a path is a deterministic function of the
inputs and the seed.

OMPL (and OpenCV, for the clearance field) are imported when a plan is requested, not at module import.
"""

from __future__ import annotations

import hashlib
import logging
import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array, check_choice, check_positive
from dressbot.core.errors import InputError, PlanningError

if TYPE_CHECKING:
    from dressbot.planning.clearance import ClearanceField

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]
PLANNERS = ("BiRRTstar", "AORRTC", "RRTstar", "InformedRRTstar", "RRTConnect")
PlannerName = Literal["BiRRTstar", "AORRTC", "RRTstar", "InformedRRTstar", "RRTConnect"]
OMPL_PLANNERS = PLANNERS[1:]


@dataclass(frozen=True)
class ImagePlannerConfig:
    """Settings of :func:`plan_opening_path`.

    Attributes:
        planner: ``"BiRRTstar"`` (compiled bidirectional informed RRT*) or an OMPL geometric planner.
        iterations: planner iterations before stopping (OMPL: termination-condition evaluations) [-].
        refine_iterations: if set, stop this many iterations after the first exact solution (or at
            ``iterations``): the search may be long in a narrow passage, the refinement of an
            asymptotically optimal planner stays short [-].
        range_px: maximum extension of one tree step [px] (0: OMPL's default; BiRRTstar needs > 0).
        validity_resolution: OMPL's motion-check resolution as a fraction of the image diagonal [-]
            (BiRRTstar validates motions by clearance bounds).
        simplify: shortcut an OMPL solution (OMPL's path simplifier); BiRRTstar always shortens its
            path (:func:`dressbot.planning.birrt_star.birrt_star`).
        margin_px: clearance BiRRTstar's motions keep from the silhouette [px] (a start or goal closer
            than that lowers it to half their clearance).
    """

    planner: PlannerName = "BiRRTstar"
    iterations: int = 20000
    range_px: float = 25.0
    validity_resolution: float = 0.004
    simplify: bool = False
    refine_iterations: int | None = 3000
    margin_px: float = 0.01

    def validate(self) -> None:
        check_choice(self.planner, "ImagePlannerConfig.planner", PLANNERS)
        if self.iterations < 1:
            raise InputError(f"ImagePlannerConfig.iterations: expected >= 1, got {self.iterations}")
        check_positive(self.validity_resolution, "ImagePlannerConfig.validity_resolution")
        if self.refine_iterations is not None and self.refine_iterations < 0:
            raise InputError(f"ImagePlannerConfig.refine_iterations: expected >= 0, got {self.refine_iterations}")
        check_positive(self.margin_px, "ImagePlannerConfig.margin_px")
        check_positive(self.range_px, "ImagePlannerConfig.range_px", strict=self.planner == "BiRRTstar")


class ImagePath(NamedTuple):
    """A planned image-space path of the feature.

    Attributes:
        waypoints_px: (n, 2) pixel waypoints (u, v) of ``xi`` from start to goal.
        length_px: path length [px].
        straight_px: straight-line distance start -> goal [px] (the lower bound of ``length_px``).
        exact: True when the path reaches the goal (OMPL "Exact solution").
    """

    waypoints_px: F64
    length_px: float
    straight_px: float
    exact: bool


class OpeningObject:
    """Validity of the two-point opening object in an obstacle mask.

    Args:
        obstacle_mask: (H, W) bool, True where the hand is (the silhouette).
        offset_px: (2,) offset from ``xi`` to one of the two points [px].
    """

    def __init__(self, obstacle_mask: NDArray[np.bool_], offset_px: ArrayLike) -> None:
        m = np.asarray(obstacle_mask)
        if m.ndim != 2:
            raise InputError(f"obstacle_mask: expected shape (H, W), got {m.shape}")
        self.mask = m.astype(bool)
        self.offset = check_array(offset_px, "offset_px", shape=(2,))
        self.height, self.width = self.mask.shape

    def point_free(self, u: float, v: float) -> bool:
        iu, iv = int(round(u)), int(round(v))
        if iu < 0 or iv < 0 or iu >= self.width or iv >= self.height:
            return False
        return not self.mask[iv, iu]

    def valid(self, u: float, v: float) -> bool:
        """Both points ``xi +- offset`` lie in the image and outside the silhouette."""
        du, dv = self.offset
        return self.point_free(u + du, v + dv) and self.point_free(u - du, v - dv)

    def segment_valid(self, a: ArrayLike, b: ArrayLike, step_px: float = 1.0) -> bool:
        """Every sample (spacing <= ``step_px``) of the straight motion a -> b is valid."""
        pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        n = max(1, int(math.ceil(float(np.linalg.norm(pb - pa)) / step_px)))
        return all(self.valid(*(pa + (pb - pa) * k / n)) for k in range(n + 1))


def _make_planner(name: str, si: Any) -> Any:
    import ompl.geometric as og

    return {"AORRTC": og.AORRTC, "RRTstar": og.RRTstar, "InformedRRTstar": og.InformedRRTstar,
            "RRTConnect": og.RRTConnect}[name](si)


def plan_opening_path(
    obstacle_mask: NDArray[np.bool_],
    start_px: ArrayLike,
    goal_px: ArrayLike,
    offset_px: ArrayLike,
    config: ImagePlannerConfig | None = None,
    seed: int = 1,
) -> ImagePath:
    """Plan a collision-free path of the opening object from ``start_px`` to ``goal_px``.

    Args:
        obstacle_mask: (H, W) bool hand silhouette.
        start_px: (2,) feature position (u, v) now [px].
        goal_px: (2,) feature goal (u, v) [px], e.g. the target fingertip.
        offset_px: (2,) half of the opening across the finger [px].
        config: planner settings.
        seed: planner seed. OMPL rejects 0, so for OMPL seeds are mapped to ``>= 1`` (``seed`` and
            ``seed + 1`` for seed 0 would collide: the mapping is ``max(seed, 0) + 1``).

    Returns:
        The path (straight line when it is collision-free).

    Raises:
        PlanningError: the start or goal is in collision, or no exact path was found in the budget.
    """
    cfg = config or ImagePlannerConfig()
    cfg.validate()
    start = check_array(start_px, "start_px", shape=(2,))
    goal = check_array(goal_px, "goal_px", shape=(2,))
    obj = OpeningObject(obstacle_mask, offset_px)
    for name, p in (("start_px", start), ("goal_px", goal)):
        if not obj.valid(*p):
            raise PlanningError(f"{name}: the opening object at {p.round(1).tolist()} collides with the hand",
                                hint="the opening offset may be wider than the gap between fingers")
    if cfg.planner == "BiRRTstar":
        return _plan_birrt_star(obj, start, goal, cfg, seed)
    return _plan_ompl(obj, start, goal, cfg, seed)


_FIELDS: OrderedDict[tuple[tuple[int, ...], bytes], ClearanceField] = OrderedDict()  # most recent last


def clearance_field(obstacle_mask: NDArray[np.bool_]) -> ClearanceField:
    """The clearance field of a mask, reused across plans on the same mask (by content; last 4 kept)."""
    from dressbot.planning.clearance import ClearanceField

    m = np.asarray(obstacle_mask, dtype=bool)
    key = (m.shape, hashlib.blake2b(np.packbits(m).tobytes(), digest_size=16).digest())
    field = _FIELDS.get(key)
    if field is None:
        field = ClearanceField(m)
        _FIELDS[key] = field
        while len(_FIELDS) > 4:
            _FIELDS.popitem(last=False)
    else:
        _FIELDS.move_to_end(key)
    return field


def clear_field_cache() -> None:
    """Forget the cached clearance fields (benchmarks time a plan with its field's construction)."""
    _FIELDS.clear()


def _plan_birrt_star(obj: OpeningObject, start: F64, goal: F64, cfg: ImagePlannerConfig, seed: int) -> ImagePath:
    from dressbot.planning.birrt_star import birrt_star

    field = clearance_field(obj.mask)
    c_start, c_goal = field.opening_clearance_px(np.stack([start, goal]), obj.offset)
    margin = min(cfg.margin_px, 0.5 * float(min(c_start, c_goal)))
    straight = float(np.linalg.norm(goal - start))
    if margin <= 1e-6:
        raise PlanningError(f"BiRRTstar: the opening object at the start or goal touches the hand (clearance "
                            f"{float(min(c_start, c_goal)):.2g} px)", hint="move the start or goal off the silhouette")
    if field.motion_free(start, goal, obj.offset, margin):
        return ImagePath(np.stack([start, goal]), straight, straight, True)
    res = birrt_star(field, start, goal, obj.offset, iterations=cfg.iterations,
                     refine_iterations=cfg.refine_iterations, range_px=cfg.range_px, seed=seed, margin_px=margin)
    pts = res.waypoints_px
    if len(pts) < 2:
        raise PlanningError(f"BiRRTstar: no path within {cfg.iterations} iterations",
                            hint="the goal may be enclosed by the hand; else raise the planner iteration budget")
    log.debug("BiRRTstar: first path at iteration %d, stopped at %d, %d waypoints", res.first_iteration,
              res.iterations, len(pts))
    pts[0], pts[-1] = start, goal
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    return ImagePath(pts, length, straight, True)


def _plan_ompl(obj: OpeningObject, start: F64, goal: F64, cfg: ImagePlannerConfig, seed: int) -> ImagePath:
    straight = float(np.linalg.norm(goal - start))
    if obj.segment_valid(start, goal):
        return ImagePath(np.stack([start, goal]), straight, straight, True)

    import ompl.base as ob
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(max(int(seed), 0) + 1)
    # OMPL plans in image coordinates divided by the image's larger side (the space is at most 1 x 1):
    # OMPL 2.0.1's AORRTC pads its neighbour radius by an absolute 1e-5 in single precision, which
    # vanishes at distances of hundreds of pixels, finds no neighbour and dereferences it (a segfault in
    # AOXRRTConnect::findNeighbour; ompl/ompl PR #1413). At unit scale the pad is far above float32's
    # resolution. The plan itself does not depend on the unit.
    scale = float(max(obj.width, obj.height))
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, float(obj.width - 1) / scale)
    bounds.setLow(1, 0.0)
    bounds.setHigh(1, float(obj.height - 1) / scale)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: obj.valid(s[0] * scale, s[1] * scale))
    # motions are checked at least every half pixel (OMPL's resolution is a fraction of the diagonal)
    diag = math.hypot(obj.width, obj.height)
    si.setStateValidityCheckingResolution(min(cfg.validity_resolution, 0.5 / diag))
    si.setup()
    pdef = ob.ProblemDefinition(si)
    s0, s1 = space.allocState(), space.allocState()
    s0[0], s0[1] = float(start[0]) / scale, float(start[1]) / scale
    s1[0], s1[1] = float(goal[0]) / scale, float(goal[1]) / scale
    pdef.setStartAndGoalStates(s0, s1)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = _make_planner(cfg.planner, si)
    if cfg.range_px > 0 and hasattr(planner, "setRange"):
        planner.setRange(cfg.range_px / scale)
    planner.setProblemDefinition(pdef)
    planner.setup()
    count = [0]
    solved_at: list[int] = []

    def terminate() -> bool:
        count[0] += 1
        if cfg.refine_iterations is not None:
            if not solved_at and pdef.hasExactSolution():
                solved_at.append(count[0])
            if solved_at and count[0] > solved_at[0] + cfg.refine_iterations:
                return True
        return count[0] > cfg.iterations

    status = planner.solve(ob.PlannerTerminationCondition(terminate))
    exact = str(status) == "Exact solution"
    if not exact:
        raise PlanningError(f"{cfg.planner}: no exact path within {cfg.iterations} iterations ({status})",
                            hint="raise the planner iteration budget")
    path = pdef.getSolutionPath()
    if cfg.simplify:
        import ompl.geometric as og

        og.PathSimplifier(si).shortcutPath(path)
    pts = scale * np.array([[st[0], st[1]] for st in path.getStates()], dtype=float)
    pts[0], pts[-1] = start, goal
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if not all(obj.segment_valid(a, b, 0.5) for a, b in zip(pts[:-1], pts[1:], strict=True)):
        raise PlanningError(f"{cfg.planner}: the solution grazes the silhouette between checks")
    return ImagePath(pts, length, straight, True)


def densify(waypoints_px: ArrayLike, step_px: float) -> F64:
    """Resample a polyline (n, 2) so that consecutive points are at most ``step_px`` apart."""
    W = check_array(waypoints_px, "waypoints_px", shape=(None, 2))
    out = [W[0]]
    for a, b in zip(W[:-1], W[1:], strict=True):
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / step_px)))
        out.extend(a + (b - a) * k / n for k in range(1, n + 1))
    return np.array(out)

"""Perception of the glove task: the glove skeleton from the torso camera, and the tree ``T`` with its
conditions (seed 000 §III-B, §III-C).

:class:`GlovePerception` segments the painted glove in an RGB-D frame of the torso camera
(``perception.glove_features``) with the glove's nominal sizes, keeps the last skeleton while the wrist
seam is hidden, keeps an occluded glove finger's last estimate (with its age; never seen: the glove's
layout on the perceived palm), places the held wrist opening by proprioception when the grippers hide
it, and gives eq. (4)'s visual feature from a rendered frame. Every such fallback is counted
(:attr:`GlovePerception.fallbacks`, in the trial record). Truth enters only in the named ablation
``perception="ground_truth"``, through the trial's :class:`~dressbot.tasks.glove.oracle.GloveOracle`,
which counts the reads.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import PerceptionError
from dressbot.garments.glove import GloveHand
from dressbot.garments.tube import BodyCapsule
from dressbot.perception.glove_features import (
    PinholeView,
    across_direction,
    angle_between_components,
    hand_mask,
    opening_segment,
    project_capsule,
    segment_components,
)
from dressbot.sim.interfaces import CameraInterface
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.decision import Conditions, Observation, tree_components
from dressbot.tasks.glove.oracle import GloveOracle
from dressbot.tasks.glove.scenario import nominal_cuff_radius_m, nominal_finger_radius_m
from dressbot.tasks.glove.scene import SEAM_GAP_M, SEAM_HEIGHT_M, SEAM_RADIUS_M, camera_view

F64 = NDArray[np.float64]
NAMES = ("wrist", "thumb", "index", "middle", "ring", "little")
#: the body continues past a component's base (finger -> palm, hand -> forearm): an opening at or just
#: past the base is still around the component [m]
BASE_EXTENSION_M = 0.025
#: a segmented glove finger shorter than this fraction of its nominal length is partly hidden (eq. (4)
#: feature: its end is not the opening); our choice
MIN_VISIBLE_FRACTION = 0.7
#: the perception fallbacks the trial record counts (``metrics["perception_fallbacks"]``)
FALLBACKS = ("seam_hidden", "held_opening_by_proprioception", "component_kept", "component_layout",
             "feature_from_grasps")


def extended_past_base(cap: BodyCapsule) -> BodyCapsule:
    """``cap`` lengthened by :data:`BASE_EXTENSION_M` beyond its base."""
    b = cap.base_array + BASE_EXTENSION_M * cap.axis
    return BodyCapsule(cap.name, (float(b[0]), float(b[1]), float(b[2])), cap.tip, cap.radius_m)


def segments_cross(a: F64, b: F64, p: F64, q: F64) -> bool:
    """Whether 2-D segments a-b and p-q intersect."""

    def orient(o: F64, u: F64, w: F64) -> float:
        return float((u[0] - o[0]) * (w[1] - o[1]) - (u[1] - o[1]) * (w[0] - o[0]))

    d1, d2, d3, d4 = orient(p, q, a), orient(p, q, b), orient(a, b, p), orient(a, b, q)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0)


class GlovePerception:
    """The glove skeleton and the decision's observation.

    Args:
        hand: the (known) hand.
        config: task configuration (perception mode, image size, planner margin).
        camera: the torso camera (None: ground-truth perception only).
        oracle: the trial's counted ground truth (the ``ground_truth`` ablation only).
        on_event: ``callable(name, detail)`` for perception events (e.g. an occluded seam).
        clock: ``callable() -> t [s]``, the trial's clock (the age of a kept estimate).
    """

    def __init__(self, hand: GloveHand, config: GloveTaskConfig, camera: CameraInterface | None,
                 oracle: GloveOracle, on_event: Callable[[str, str], None] | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        self.hand, self.cfg, self.camera, self.oracle = hand, config, camera, oracle
        self._clock = clock or (lambda: 0.0)
        #: nominal (catalogue) sizes of the glove: the wrist opening and the five glove fingers [m]
        self.cuff_radius_m = nominal_cuff_radius_m(hand)
        self.finger_radii_m = tuple(nominal_finger_radius_m(hand, i) for i in range(len(hand.fingers)))
        #: perception fallbacks so far, by kind (:data:`FALLBACKS`)
        self.fallbacks: Counter[str] = Counter()
        #: per component name, (c1, c2, time seen [s]) of its last segmentation
        self._seen: dict[str, tuple[F64, F64, float]] = {}
        #: age [s] of each component's estimate in the last skeleton (0: seen in that frame)
        self.ages_s: dict[str, float] = {}
        #: the decision's view (full-size image geometry); segmentation runs on the rendered size
        self.view: PinholeView = camera_view(config.image_width, config.image_height)
        w, h = int(config.image_width * config.render_scale), int(config.image_height * config.render_scale)
        self.render_view: PinholeView = camera_view(w, h)
        self._on_event = on_event
        self._mask: NDArray[np.bool_] | None = None
        self._last_skeleton: dict[str, F64] | None = None

    def _event(self, name: str, detail: str) -> None:
        if self._on_event is not None:
            self._on_event(name, detail)

    def skeleton(self, held_opening_m: F64 | None = None) -> dict[str, F64]:
        """Perceived glove skeleton (ground truth, or colour segmentation of an RGB-D frame).

        Args:
            held_opening_m: centre (3,) [m] of the wrist opening from the grippers holding it (pulling),
                or None.
        """
        if self.cfg.perception == "ground_truth":
            return self.oracle.skeleton("ground_truth_perception")
        if self.camera is None:
            raise PerceptionError("image perception needs the torso camera")
        rgb, depth = self.camera.rgbd()
        radii = {"wrist": SEAM_RADIUS_M}
        for n, r in zip(NAMES[1:], self.finger_radii_m, strict=True):
            radii[n] = r
        try:
            est = segment_components(rgb, depth, self.render_view, radii, self.hand.root.base_array,
                                     near=(self.hand.root, *self.hand.fingers))
        except PerceptionError:
            # the wrist seam is hidden (under Baxter's wrist and gripper); a tracker keeps the last
            # perceived skeleton; with none yet, perception has failed
            if self._last_skeleton is None:
                raise
            last = self._last_skeleton
            # while the grippers hold the opening, the glove moved with them since the last frame
            shift = np.zeros(3) if held_opening_m is None else held_opening_m - last["c_1_1"]
            self.fallbacks["seam_hidden"] += 1
            self._event("occluded", "wrist seam not visible: last skeleton moved with the grasp")
            return {k: v + shift for k, v in last.items()}
        now = self._clock()
        for n, e in est.items():
            self._seen[n] = (e.c1.copy(), e.c2.copy(), now)
        out: dict[str, F64] = {}
        missing = []
        for k, n in enumerate(NAMES):
            if n in est:
                out[f"c_{k + 1}_1"], out[f"c_{k + 1}_2"] = est[n].c1, est[n].c2
                self.ages_s[n] = 0.0
            else:
                missing.append(k)
        if "wrist" in est:
            # the seam runs along the back of the palm: back to the opening's centre line (known hand pose)
            e = est["wrist"]
            dorsal = self.hand.R[:, 1]
            u = (e.c2 - e.c1) / max(float(np.linalg.norm(e.c2 - e.c1)), 1e-9)
            out["c_1_1"] = e.c1 - SEAM_HEIGHT_M * dorsal
            out["c_1_2"] = e.c2 + SEAM_GAP_M * u - SEAM_HEIGHT_M * dorsal
        if held_opening_m is not None and self._hidden(held_opening_m + SEAM_HEIGHT_M * self.hand.R[:, 1], depth):
            # the grippers hide the opening they hold: proprioception places it
            self.fallbacks["held_opening_by_proprioception"] += 1
            out["c_1_1"] = held_opening_m
        for k in missing:  # an occluded glove finger: its last estimate with its age, or the glove's layout
            n = NAMES[k]
            if n in self._seen:
                c1, c2, t_seen = self._seen[n]
                self.fallbacks["component_kept"] += 1
                self.ages_s[n] = now - t_seen
                self._event("occluded", f"{n} glove finger not segmented: its estimate of {now - t_seen:.1f} s ago")
            else:
                c1, c2 = self._layout(k - 1, out["c_1_2"])
                self.fallbacks["component_layout"] += 1
                self.ages_s[n] = float("inf")
                self._event("occluded", f"{n} glove finger never segmented: the glove's layout on the palm")
            out[f"c_{k + 1}_1"], out[f"c_{k + 1}_2"] = c1.copy(), c2.copy()
        self._last_skeleton = dict(out)
        return out

    def forget(self, name: str) -> None:
        """Drop the kept estimate of component ``name`` (a grasp found nothing there: it is stale)."""
        self._seen.pop(name, None)

    def _layout(self, i: int, c12: F64) -> tuple[F64, F64]:
        """Where the glove's layout puts glove finger ``i`` given the perceived palm end ``c12`` [m]: its
        opening on hand finger ``i``'s axis at the palm end's depth along the hand (clamped to the finger),
        its tip a finger length further along (nominal glove: the hand's finger length)."""
        f = self.hand.fingers[i]
        s = self.hand.root_coordinate(c12) - self.hand.root_coordinate(f.tip_array)
        c1 = f.point_at_depth(float(np.clip(s, 0.0, f.length_m)))
        return c1, c1 - f.length_m * f.axis

    def opening_feature(self, finger: int) -> F64 | None:
        """Eq. (4)'s visual feature: the centre (3,) [m] of glove finger ``finger``'s opening in a new
        RGB-D frame (its painted proxy segmented with the nominal radius), None if it is not segmented or
        its visible segment is shorter than :data:`MIN_VISIBLE_FRACTION` of the (nominal) finger length.
        The ``ground_truth`` ablation reads the held opening's true centre from the oracle."""
        if self.cfg.perception == "ground_truth":
            return self.oracle.opening_feature_m()
        if self.camera is None:
            raise PerceptionError("image perception needs the torso camera")
        rgb, depth = self.camera.rgbd()
        name = NAMES[finger + 1]
        est = segment_components(rgb, depth, self.render_view, {name: self.finger_radii_m[finger]},
                                 self.hand.root.base_array, near=(self.hand.root, *self.hand.fingers),
                                 names=(name,))
        if name not in est:
            return None
        e = est[name]
        # a segment cut short by the arms in front of it does not end at the opening
        length = float(np.linalg.norm(e.c2 - e.c1))
        if length < MIN_VISIBLE_FRACTION * self.hand.fingers[finger].length_m:
            return None
        return e.c1  # the opening's centre (segment_components takes the capsule's end cap off)

    def _hidden(self, p_world: F64, depth: NDArray[np.float32], margin_m: float = 0.02,
                radius_m: float = 0.02) -> bool:
        """True if something is more than ``margin_m`` in front of ``p_world`` anywhere within ``radius_m``
        of it in the depth image (the seam's end is then partly hidden and its estimate biased)."""
        view = self.render_view
        uv = view.project(p_world)[0]
        r = max(1, int(round(radius_m * view.pixels_per_m(p_world))))
        u, v = int(round(uv[0])), int(round(uv[1]))
        if not (0 <= u < depth.shape[1] and 0 <= v < depth.shape[0]):
            return True
        z = float((view.T_world_camera[:3, :3].T @ (p_world - view.T_world_camera[:3, 3]))[2])
        win = depth[max(0, v - r):v + r + 1, max(0, u - r):u + r + 1]
        return bool(np.any((win > 0.0) & (win < z - margin_m)))

    def body_targets(self) -> tuple[list[F64], list[F64]]:
        h = self.hand
        return [h.root.base_array] + [f.base_array for f in h.fingers], [h.root.tip_array] + [
            f.tip_array for f in h.fingers]

    def observe(self, ee_force_n: float, held_opening_m: F64 | None = None) -> tuple[Observation, dict[str, F64]]:
        """The tree T with its conditions from perception, and the skeleton used.

        Args:
            ee_force_n: the end-effector force of the caught test [N] (from the wrench estimates).
            held_opening_m: see :meth:`skeleton`.
        """
        sk = self.skeleton(held_opening_m)
        b1, b2 = self.body_targets()
        comps = tree_components(sk, b1, b2, NAMES)
        stadia = [project_capsule(self.view, extended_past_base(c)) for c in (self.hand.root, *self.hand.fingers)]
        conds: dict[str, Conditions] = {}
        for comp in comps:
            k = comp.index
            radius = self.cuff_radius_m if k == 0 else self.finger_radii_m[k - 1]
            a, b = opening_segment(self.view, comp.c1, radius, across_direction(stadia[k]))
            around = segments_cross(a, b, stadia[k].p0, stadia[k].p1)
            misplaced = False
            if k > 0 and not around:
                misplaced = any(segments_cross(a, b, stadia[j].p0, stadia[j].p1) for j in range(1, 6) if j != k)
            angle = angle_between_components(comp.c1, comp.c2, comp.b1, comp.b2)
            conds[comp.name] = Conditions(around, misplaced, angle)
        return Observation(comps, conds, ee_force_n), sk

    def opening_on(self, obs: Observation, k: int) -> int | None:
        """The hand finger whose projected axis the perceived opening of glove finger ``k - 1`` crosses."""
        comp = obs.components[k]
        radius = self.finger_radii_m[k - 1]
        for j in range(1, 6):
            st = project_capsule(self.view, extended_past_base(self.hand.fingers[j - 1]))
            a, b = opening_segment(self.view, comp.c1, radius, across_direction(st))
            if segments_cross(a, b, st.p0, st.p1):
                return j - 1
        return None

    def obstacle_mask(self) -> NDArray[np.bool_]:
        """The hand's silhouette in the decision's image (the planner's obstacles)."""
        if self._mask is None:
            self._mask = hand_mask(self.view, self.hand.fingers, self.cfg.planner.margin_px)
        return self._mask

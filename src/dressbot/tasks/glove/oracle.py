"""The glove task's one door to ground truth: :class:`GloveOracle`, which counts every read.

Perception and control should learn about the glove only from images and forces. Where the task still
reads the simulated glove (issue 12 removes these reads), it does so here, by kind, and the trial record
carries the counts (``metrics["oracle_reads"]``):

* ``ground_truth_perception`` — the skeleton itself (the named ablation ``perception="ground_truth"``);
* ``occlusion_fallback`` — an image-perceived skeleton whose glove finger was not segmented takes the
  true value;
* ``true_radii`` — the trial's true tube radii (segmentation, the "around" test, grasp points, the
  planner's opening object);
* ``opening_feature`` — eq. (4)'s visual feature: the true centre of the held opening (noise is added by
  the primitive);
* ``finger_entry`` — whether the held opening has passed over a fingertip (base-to-tip's end).

Scoring and recording (success, Fig. 4's "needed", episode files) read the glove through
:attr:`GloveOracle.for_evaluation`, which is not a perception read and is not counted.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
from numpy.typing import NDArray

from dressbot.garments.glove import N_FINGERS, GloveModel
from dressbot.garments.glove_coupling import FingerEntry, GloveCoupling

F64 = NDArray[np.float64]

KINDS = ("ground_truth_perception", "occlusion_fallback", "true_radii", "opening_feature", "finger_entry")


class GloveOracle:
    """Counted ground-truth reads of the world's glove.

    Args:
        coupling: the glove registered with the world.
    """

    def __init__(self, coupling: GloveCoupling) -> None:
        self._coupling = coupling
        self.reads: Counter[str] = Counter()
        self._entries_seen = 0

    def counts(self) -> dict[str, int]:
        """Reads so far, per kind (every kind listed, zeros included)."""
        return {k: int(self.reads[k]) for k in KINDS}

    def skeleton(self, kind: str) -> dict[str, F64]:
        """The true skeleton points ``c_<k>_<1|2>`` [m] (``kind``: why it is read, one of :data:`KINDS`)."""
        self.reads[kind] += 1
        return self._coupling.model.skeleton()

    def cuff_radius_m(self) -> float:
        """The true rest radius of the wrist opening [m]."""
        self.reads["true_radii"] += 1
        return self._coupling.model.cuff.rest_radius_m

    def finger_radius_m(self, i: int) -> float:
        """The true rest radius of glove finger ``i`` (0 = thumb) [m]."""
        self.reads["true_radii"] += 1
        return self._coupling.model.finger_tubes[i].rest_radius_m

    def finger_radii_m(self) -> list[float]:
        """The true rest radii of the five glove fingers [m]."""
        self.reads["true_radii"] += 1
        return [self._coupling.model.finger_tubes[i].rest_radius_m for i in range(N_FINGERS)]

    def opening_feature_m(self) -> F64 | None:
        """The true centre (3,) [m] of the opening held by a base-to-tip grasp (None: no such hold)."""
        self.reads["opening_feature"] += 1
        return self._coupling.opening_feature_m()

    def new_finger_entry(self) -> FingerEntry | None:
        """The fingertip entry of the held opening since the last call, if any."""
        self.reads["finger_entry"] += 1
        entries = self._coupling.entries
        if len(entries) > self._entries_seen:
            self._entries_seen = len(entries)
            return entries[-1]
        return None

    @property
    def peak_hand_contact_n(self) -> float:
        """Largest contact force of a held opening on the hand so far [N] (for the record only)."""
        return self._coupling.peak_hand_contact_n

    @property
    def garment_events(self) -> list[tuple[float, str, str]]:
        """The world's glove events (grasps, entries, resettling), for the record only."""
        return list(self._coupling.events)

    @property
    def for_evaluation(self) -> GloveModel:
        """The glove model, for scoring and recording only (never for perception, decision or control)."""
        return self._coupling.model

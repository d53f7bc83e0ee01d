"""Initial states of the glove experiments, drawn from stated distributions (seed 000 §IV-B to §IV-D).

Table I (:func:`sample_table1`): the robot holds the glove by the wrist opening placed around the PIP
joints (+-10 mm); each hand finger is inside its own glove finger (p = 0.55), inside a neighbouring glove finger
(p = 0.15, not the thumb) or in none (p = 0.30; thumb 0.40), at a shallow depth U(0, 0.015) m; free
glove finger openings hang 5-20 mm beyond their fingertip with a lateral offset N(0, 12 mm); the glove
starts tilted by U(0, 25) deg. Glove parameters: cuff radius U(0.88, 1.0) x the palm's
girth-equivalent radius, mu U(0.3, 0.6), finger
radius ratio U(0.95, 1.15), size ratio U(0.98, 1.06). None of these is fitted to the paper's results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dressbot.core.errors import InputError
from dressbot.core.rng import substream
from dressbot.garments.glove import N_FINGERS, GloveHand, GloveModel, GloveParams, GloveState
from dressbot.tasks.glove.hand import pip_root_depth_m

P_OWN = 0.55
P_NEIGHBOUR = 0.15
P_OWN_THUMB = 0.60
FREE_OFFSET_SIGMA_M = 0.012
TILT_MAX_DEG = 25.0
PIP_JITTER_M = 0.01  # the wrist opening is placed "approximately around the PIP joints": +-10 mm
CUFF_RATIO_RANGE = (0.88, 1.0)  # cuff rest radius / palm girth-equivalent radius
FINGER_RATIO_RANGE = (0.95, 1.15)  # glove finger rest radius / hand finger radius
START_DEPTH_RANGE_M = (0.0, 0.015)


@dataclass(frozen=True)
class Scenario:
    """One initial condition: glove parameters and initial state (copied into each model)."""

    params: GloveParams
    state: GloveState
    label: str

    def model(self, hand: GloveHand) -> GloveModel:
        return GloveModel(hand, self.params, self.state.copy())


def nominal_cuff_radius_m(hand: GloveHand) -> float:
    """The glove's nominal (catalogue) wrist opening radius for this hand [m]: the middle of the sizing
    range. Perception and control use it; a trial's true radius is drawn around it."""
    return 0.5 * (CUFF_RATIO_RANGE[0] + CUFF_RATIO_RANGE[1]) * hand.root.radius_m


def nominal_finger_radius_m(hand: GloveHand, i: int) -> float:
    """Glove finger ``i``'s nominal rest radius for this hand [m] (the middle of its sizing range)."""
    return 0.5 * (FINGER_RATIO_RANGE[0] + FINGER_RATIO_RANGE[1]) * hand.fingers[i].radius_m


def sample_params(rng: np.random.Generator, hand: GloveHand) -> GloveParams:
    return GloveParams(
        cuff_rest_radius_m=float(rng.uniform(*CUFF_RATIO_RANGE) * hand.root.radius_m),
        friction_coefficient=float(rng.uniform(0.3, 0.6)),
        finger_radius_ratio=tuple(float(x) for x in rng.uniform(*FINGER_RATIO_RANGE, size=N_FINGERS)),
        size_ratio=float(rng.uniform(0.98, 1.06)),
    )


def _base_state(hand: GloveHand, rng: np.random.Generator, tilt_deg: float) -> GloveState:
    R = hand.R
    phi = rng.uniform(0, 2 * math.pi)
    lat = math.cos(phi) * R[:, 0] + math.sin(phi) * 0.3 * R[:, 1]
    lat /= np.linalg.norm(lat)
    palm = float(hand.root.length_m - hand.knuckle_root_m[2])
    fold = palm * math.tan(math.radians(tilt_deg)) * lat
    tips = hand.tip_root_m
    return GloveState(
        root_depth_m=pip_root_depth_m(hand) + float(rng.uniform(-PIP_JITTER_M, PIP_JITTER_M)),
        fold_m=fold,
        contains=[()] * N_FINGERS,
        finger_depth_m=np.zeros(N_FINGERS),
        opening_root_m=tips - rng.uniform(0.005, 0.02, size=N_FINGERS),
        free_offset_m=np.array([rng.normal(0, FREE_OFFSET_SIGMA_M) * R[:, 0]
                                + rng.normal(0, 0.3 * FREE_OFFSET_SIGMA_M) * R[:, 1] for _ in range(N_FINGERS)]),
    )


def _finalise(hand: GloveHand, params: GloveParams, st: GloveState, rng: np.random.Generator) -> GloveState:
    for i, c in enumerate(st.contains):
        if c:
            st.finger_depth_m[i] = float(rng.uniform(*START_DEPTH_RANGE_M))
            st.free_offset_m[i] = np.zeros(3)
    m = GloveModel(hand, params, st)
    # the palm fabric cannot be longer than its rest length: the root sits at most L_p past each opening
    for i in range(N_FINGERS):
        lim = m.opening_root_coordinate(i) + float(m.palm_length_m[i])
        st.root_depth_m = min(st.root_depth_m, lim)
    return st


def sample_table1(hand: GloveHand, seed: int) -> Scenario:
    """Initial condition of a Table I trial (all three methods get the same one for a seed)."""
    rng = substream(seed, "glove.initial")
    params = sample_params(rng, hand)
    st = _base_state(hand, rng, float(rng.uniform(0.0, TILT_MAX_DEG)))
    contains: list[list[int]] = [[] for _ in range(N_FINGERS)]
    for j in range(N_FINGERS):
        u = rng.uniform()
        if j == 0:
            g = 0 if u < P_OWN_THUMB else None
        elif u < P_OWN:
            g = j
        elif u < P_OWN + P_NEIGHBOUR:
            nb = [k for k in (j - 1, j + 1) if 1 <= k < N_FINGERS]
            g = int(rng.choice(nb))
        else:
            g = None
        if g is not None and len(contains[g]) < 2:
            contains[g].append(j)
    st.contains = [tuple(sorted(c)) for c in contains]
    st = _finalise(hand, params, st, rng)
    return Scenario(params, st, "table1")


def sample_misplaced(hand: GloveHand, seed: int, n_misplaced: int) -> Scenario:
    """Fig. 4: ``n_misplaced`` (1-4) glove fingers placed on wrong hand fingers, the rest on their own.

    The misplaced glove fingers (among index..little) are a random derangement of the chosen hand fingers
    (so every hand finger is in exactly one glove finger); no fold (tilt U(0, 5) deg).
    """
    if not 1 <= n_misplaced <= 4:
        raise InputError(f"n_misplaced: expected 1..4, got {n_misplaced}")
    rng = substream(seed, f"glove.misplaced.{n_misplaced}")
    params = sample_params(rng, hand)
    st = _base_state(hand, rng, float(rng.uniform(0.0, 5.0)))
    contains: list[tuple[int, ...]] = [(i,) for i in range(N_FINGERS)]
    if n_misplaced == 1:
        # one glove finger on a neighbour; the neighbour's own glove finger hangs free (not misplaced)
        i = int(rng.integers(1, N_FINGERS))
        nb = [k for k in (i - 1, i + 1) if 1 <= k < N_FINGERS]
        j = int(rng.choice(nb))
        contains[i] = (j,)
        contains[j] = ()
    else:
        chosen = sorted(int(x) for x in rng.choice(np.arange(1, N_FINGERS), size=n_misplaced, replace=False))
        while True:
            perm = list(rng.permutation(chosen))
            if all(p != c for p, c in zip(perm, chosen, strict=True)):
                break
        for g, h in zip(chosen, perm, strict=True):
            contains[g] = (int(h),)
    st.contains = contains
    st = _finalise(hand, params, st, rng)
    return Scenario(params, st, f"misplaced_{n_misplaced}")


def sample_fig5(hand: GloveHand, seed: int) -> Scenario:
    """Fig. 5: the glove's middle finger around the ring finger (ring's own glove finger hangs free)."""
    rng = substream(seed, "glove.fig5")
    params = sample_params(rng, hand)
    st = _base_state(hand, rng, float(rng.uniform(0.0, 5.0)))
    contains: list[tuple[int, ...]] = [(i,) for i in range(N_FINGERS)]
    contains[2] = (3,)
    contains[3] = ()
    st.contains = contains
    st = _finalise(hand, params, st, rng)
    return Scenario(params, st, "fig5")

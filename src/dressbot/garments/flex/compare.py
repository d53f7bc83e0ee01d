"""Agreement of the reduced-order opening-over-tip rule with flex cloth, over sampled configurations.

Each sample is an opening pulled over a fingertip from a lateral offset and a tilt; the reduced-order
prediction and the flex run each give one of *entered*, *caught*, *slid_off*, and the comparison is a
confusion matrix. The reduced-order prediction is ``garments.tube.opening_at_tip``, the rule the glove
model uses: *entered* when the ring stretched by the compliance ``c`` clears the finger, *caught* when it
would clear with the catching band ``b`` more, *slid_off* otherwise (before the catching band, a ring that
did not enter was *caught* whenever its rim met the tip, up to ``r + c + rho`` off the axis).

The T-shirt comparison (:func:`compare_tshirt_sleeve`) pulls the flex sleeve
(:func:`~dressbot.garments.flex.sleeve.pull_sleeve_over_arm`) and steps the reduced-order
:class:`~dressbot.garments.tshirt.ArmholeModel` along the same gripper path, one arm chain per inclination,
and classifies both ends the same way (:func:`reduced_order_sleeve_outcome`).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from dressbot.core.geometry import BodyCapsule
from dressbot.core.rng import substream
from dressbot.garments.flex.sleeve import (
    JERSEY,
    FlexSleeve,
    chain_point,
    depth_class,
    path_side,
    pull_sleeve_over_arm,
)
from dressbot.garments.flex.tube import FingerSpec, FlexMaterial, FlexTube, Outcome, pull_onto_tip
from dressbot.garments.jacket import ArmholeState, JacketParams, advance_armhole
from dressbot.garments.tshirt import ArmholeModel, TShirtParams
from dressbot.garments.tube import opening_at_tip

OUTCOMES: tuple[Outcome, ...] = ("entered", "caught", "slid_off", "diverged")


def reduced_order_outcome(lateral_m: float, tilt_rad: float, ring_radius_m: float, finger: FingerSpec,
                          compliance_m: float, catch_band_m: float) -> Outcome:
    """The reduced-order rule's outcome (:func:`~dressbot.garments.tube.opening_at_tip`) for an opening of
    (inner) radius ``ring_radius_m``, fabric compliance ``compliance_m`` and catching band ``catch_band_m``
    centred ``lateral_m`` off the finger axis at the tip, its plane tilted ``tilt_rad`` about the grasp
    line."""
    cap = BodyCapsule("finger", (0.0, 0.0, -finger.length_m), (0.0, 0.0, 0.0), finger.radius_m)
    centre = np.array([0.0, lateral_m, 0.0])
    normal = np.array([0.0, -math.sin(tilt_rad), math.cos(tilt_rad)])
    return opening_at_tip(centre, normal, ring_radius_m, cap, compliance_m, catch_band_m)


@dataclass
class Comparison:
    """Outcomes of the two models on the same samples."""

    samples: list[dict[str, float | str]] = field(default_factory=list)

    def matrix(self) -> dict[str, dict[str, int]]:
        """``matrix[reduced_order][flex]`` counts."""
        c = Counter((str(s["reduced_order"]), str(s["flex"])) for s in self.samples)
        return {r: {f: c[(r, f)] for f in OUTCOMES} for r in OUTCOMES[:3]}

    @property
    def agreement(self) -> float:
        n = len(self.samples)
        return sum(1 for s in self.samples if s["reduced_order"] == s["flex"]) / n if n else float("nan")

    def disagreements(self) -> dict[str, dict[str, float]]:
        """Per kind of disagreement (``"<reduced>-><flex>"``): count and mean offset [mm] and tilt [deg]."""
        out: dict[str, dict[str, float]] = {}
        for s in self.samples:
            if s["reduced_order"] == s["flex"]:
                continue
            k = f"{s['reduced_order']}->{s['flex']}"
            d = out.setdefault(k, {"n": 0, "lateral_mm": 0.0, "tilt_deg": 0.0})
            d["n"] += 1
            d["lateral_mm"] += 1000.0 * float(s["lateral_m"])
            d["tilt_deg"] += float(s["tilt_deg"])
        for d in out.values():
            d["lateral_mm"] = round(d["lateral_mm"] / d["n"], 2)
            d["tilt_deg"] = round(d["tilt_deg"] / d["n"], 1)
        return out


def compare_glove_entry(n: int, seed: int, lateral_sigma_m: float, tilt_max_deg: float, compliance_m: float,
                        catch_band_m: float, tube: FlexTube | None = None, material: FlexMaterial | None = None,
                        finger: FingerSpec | None = None, progress: bool = False) -> Comparison:
    """Sample ``n`` entries (offset ``|N(0, lateral_sigma_m)|``, tilt ``U(0, tilt_max_deg)``; seed ``seed``)
    and classify each with both models (the reduced-order rule with ``compliance_m`` and ``catch_band_m``).
    The flex tube's inner radius is the reduced-order ring radius."""
    material = material or FlexMaterial()
    finger = finger or FingerSpec()
    tube = tube or FlexTube(radius_m=1.05 * finger.radius_m + 0.5 * material.thickness_m)
    inner = tube.radius_m - 0.5 * material.thickness_m
    rng = substream(seed, "flex.compare.glove_entry")
    out = Comparison()
    for _ in tqdm(range(n), desc="flex entries", unit="run", disable=not progress):
        lateral = abs(float(rng.normal(0.0, lateral_sigma_m)))
        tilt = math.radians(float(rng.uniform(0.0, tilt_max_deg)))
        ro = reduced_order_outcome(lateral, tilt, inner, finger, compliance_m, catch_band_m)
        run = pull_onto_tip(tube, material, finger, lateral_m=lateral, tilt_rad=tilt)
        out.samples.append({"lateral_m": round(lateral, 6), "tilt_deg": round(math.degrees(tilt), 2),
                            "reduced_order": ro, "flex": run.outcome, "flex_force_p95_n": round(run.force_p95_n, 4)})
    return out


def reduced_order_sleeve_outcome(model: ArmholeModel, gripper_depth_m: float, stuck_lag_m: float) -> tuple[str, str]:
    """Outcome and depth class of an armhole at the end of a pull, by the flex sleeve's rules: caught on the
    fingers -> ``stuck_on_hand``; on the arm but lagging the grippers' armhole centre by more than
    ``stuck_lag_m`` -> ``stuck_on_hand`` / ``stuck_on_elbow`` (by where it is); on the arm -> ``on_arm`` with
    :func:`~dressbot.garments.flex.sleeve.depth_class`; missed or back before the fingertips ->
    ``slid_off``; slipped out of the gripper -> ``dropped`` (the flex grasp cannot drop)."""
    st = model.state
    if st.state == "caught_fingers":
        return "stuck_on_hand", ""
    if st.state == "dropped":
        return "dropped", ""
    if st.state != "on_arm":
        return "slid_off", ""
    if gripper_depth_m - st.depth_m > stuck_lag_m:
        return ("stuck_on_hand" if st.depth_m < model.chain[0].length_m else "stuck_on_elbow"), ""
    return "on_arm", depth_class(st.depth_m, model.chain)


def run_reduced_order_sleeve(params: TShirtParams, chain: tuple[BodyCapsule, ...], start_depth_m: float,
                             end_depth_m: float, speed_m_s: float, hold_s: float, dt_s: float, stuck_lag_m: float,
                             approach_axis: NDArray[np.float64] | None = None, lateral_m: float = 0.0
                             ) -> dict[str, Any]:
    """Step an ``ArmholeModel`` every ``dt_s`` along the flex pull's gripper path (straight along the hand
    axis at ``speed_m_s``, approach axis ``approach_axis`` (default the hand axis), grasp ``hang_m`` above
    the armhole centre in the armhole plane, as :func:`~dressbot.garments.tshirt.ring_frame` hangs it,
    displaced ``lateral_m`` along :func:`~dressbot.garments.flex.sleeve.path_side`);
    return its outcome, depth class, final depth [m] and the gripper-force magnitudes [N] per step."""
    model = ArmholeModel(params, chain)
    hand = chain[0]
    a = hand.axis
    n_app = a if approach_axis is None else np.asarray(approach_axis, dtype=float) / np.linalg.norm(approach_axis)
    up = np.array([0.0, 0.0, 1.0]) - float(n_app[2]) * n_app
    up /= np.linalg.norm(up)
    side = lateral_m * path_side(a)
    pull_s = (end_depth_m - start_depth_m) / speed_m_s
    n = int(round((pull_s + hold_s) / dt_s)) + 1
    t = np.arange(n) * dt_s
    force = []
    for ti in t:
        centre = hand.point_at_depth(start_depth_m + speed_m_s * min(float(ti), pull_s)) + side
        upd = model.update(float(ti), centre + params.hang_m * up, n_app)
        force.append(float(np.linalg.norm(upd.force_on_gripper_n)))
    outcome, depth = reduced_order_sleeve_outcome(model, end_depth_m, stuck_lag_m)
    return {"outcome": outcome, "depth": depth, "depth_m": float(model.state.depth_m), "t_s": t,
            "force_n": np.asarray(force), "events": [e for _, e in model.state.events]}


@dataclass
class SleeveComparison:
    """Flex sleeve vs reduced-order armhole, one row per inclination."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    sim_s: float = 0.0

    @property
    def agreement(self) -> float:
        """Share of rows whose outcome and depth class agree."""
        n = len(self.rows)
        return sum(1 for r in self.rows if r["agree"]) / n if n else float("nan")

    @property
    def outcome_agreement(self) -> float:
        """Share of rows whose outcome agrees (depth class ignored)."""
        n = len(self.rows)
        return sum(1 for r in self.rows if r["flex"] == r["reduced_order"]) / n if n else float("nan")

    @property
    def real_time_factor(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("inf")


def compare_tshirt_sleeve(chains: Mapping[float, tuple[BodyCapsule, ...]], params: TShirtParams,
                          start_depth_m: float, end_before_shoulder_m: float, speed_m_s: float = 0.1,
                          sleeve: FlexSleeve | None = None, material: FlexMaterial | None = None,
                          stuck_lag_m: float = 0.1, hold_s: float = 0.2, timestep_s: float = 0.002,
                          sample_every: int = 10, approach_axis: NDArray[np.float64] | None = None,
                          lateral_offsets_m: tuple[float, ...] = (0.0,), progress: bool = False) -> SleeveComparison:
    """For each inclination [deg] -> arm chain (hand, forearm, upper arm), pull the flex sleeve from
    ``start_depth_m`` to ``end_before_shoulder_m`` before the shoulder along the chain and step the
    reduced-order armhole along the same path (gripper approach axis ``approach_axis`` for every chain, e.g.
    the taught one; None: each chain's hand axis), at each of ``lateral_offsets_m`` (sideways path errors);
    one row per inclination and offset with both outcomes, their agreement,
    the grasp-force percentiles and the RMS difference of the force magnitudes (reduced-order sampled at
    the flex samples' times)."""
    sleeve = sleeve or FlexSleeve.from_tshirt(params.armhole_radius_m, params.hang_m)
    material = material or replace(JERSEY, friction=params.friction_coefficient)
    out = SleeveComparison()
    cases = [(inc, off) for inc in sorted(chains) for off in lateral_offsets_m]
    for inc, off in tqdm(cases, desc="flex sleeves", unit="run", disable=not progress):
        chain = chains[inc]
        end = sum(c.length_m for c in chain) - end_before_shoulder_m
        t0 = time.perf_counter()
        run = pull_sleeve_over_arm(chain, start_depth_m, end, sleeve, material, params.friction_coefficient,
                                   speed_m_s=speed_m_s, hold_s=hold_s, timestep_s=timestep_s,
                                   sample_every=sample_every, stuck_lag_m=stuck_lag_m, approach_axis=approach_axis,
                                   lateral_m=off)
        out.wall_s += time.perf_counter() - t0
        out.sim_s += run.sim_s
        ro = run_reduced_order_sleeve(params, chain, start_depth_m, end, speed_m_s, hold_s,
                                      sample_every * timestep_s, stuck_lag_m, approach_axis, off)
        flex_f = np.linalg.norm(np.asarray(run.grasp_force_n).reshape(-1, 3), axis=1)
        ro_f = np.interp(np.asarray(run.t_s), ro["t_s"], ro["force_n"]) if len(run.t_s) else np.zeros(0)
        rms = float(np.sqrt(np.mean((flex_f - ro_f) ** 2))) if flex_f.size else float("nan")
        out.rows.append({
            "inclination_deg": float(inc), "lateral_m": float(off),
            "flex": run.outcome, "flex_depth": run.depth, "flex_rim_depth_m": round(run.rim_depth_m, 4),
            "reduced_order": ro["outcome"], "reduced_order_depth": ro["depth"],
            "reduced_order_depth_m": round(ro["depth_m"], 4), "reduced_order_events": ro["events"],
            "agree": run.outcome == ro["outcome"] and run.depth == ro["depth"],
            "flex_grasp_force_p95_n": round(run.grasp_force_p95_n, 4),
            "reduced_order_force_p95_n": round(float(np.percentile(ro["force_n"], 95)), 4),
            "force_rms_diff_n": round(rms, 4),
            "flex_detail": run.detail,
            "flex_real_time_factor": round(run.real_time_factor, 3),
        })
    return out


#: the sleeveless jacket's shell (seed 003): a woven jacket/vest shell fabric is 0.15-0.30 kg/m^2 as sold; 0.2
#: kg/m^2 and 1 mm thickness are our choice; stretch and contact time constants as the glove's; friction is
#: ``JacketParams.friction_coefficient`` (set by :func:`compare_jacket_armhole`)
JACKET_SHELL = FlexMaterial(mass_per_area_kg_m2=0.2, thickness_m=0.001)


def reduced_order_jacket_outcome(state: ArmholeState, chain: tuple[BodyCapsule, ...], gripper_depth_m: float,
                                 stuck_lag_m: float) -> tuple[str, str, float]:
    """Outcome, depth class and chain depth [m] of the reduced-order jacket armhole at the end of a pull, by
    the flex sleeve's rules: caught (the gripper force passed ``caught_force_n``) -> ``stuck_on_hand`` /
    ``stuck_on_elbow`` by where the ring is; slid off over the hand -> ``slid_off``; at the shoulder (done)
    -> ``on_arm`` / ``at_shoulder``; else ``on_arm`` by depth, or stuck when it lags the grippers by more
    than ``stuck_lag_m``."""
    if state.done:
        total = sum(c.length_m for c in chain)
        return "on_arm", "at_shoulder", total
    if state.slid_off or state.segment < 0:
        return "slid_off", "", float("nan")
    depth = sum(c.length_m for c in chain[: state.segment]) + state.depth_m
    if state.caught or gripper_depth_m - depth > stuck_lag_m:
        return ("stuck_on_hand" if depth < chain[0].length_m else "stuck_on_elbow"), "", depth
    return "on_arm", depth_class(depth, chain), depth


def run_reduced_order_jacket(params: JacketParams, chain: tuple[BodyCapsule, ...], start_depth_m: float,
                             end_depth_m: float, speed_m_s: float, hold_s: float, dt_s: float, stuck_lag_m: float,
                             lateral_m: float = 0.0) -> dict[str, Any]:
    """Step the reduced-order jacket armhole (:func:`~dressbot.garments.jacket.advance_armhole`, around the
    hand at ``start_depth_m`` as after the user reached in) every ``dt_s`` with its ring centre following
    the chain's axis (:func:`~dressbot.garments.flex.sleeve.chain_point`) at ``speed_m_s`` to
    ``end_depth_m``, displaced ``lateral_m`` sideways; its outcome, depth class, final depth [m] and the
    gripper-force magnitudes [N] per step."""
    st = ArmholeState(segment=0, depth_m=start_depth_m)
    side = lateral_m * path_side(chain[0].axis)
    pull_s = (end_depth_m - start_depth_m) / speed_m_s
    n = int(round((pull_s + hold_s) / dt_s)) + 1
    t = np.arange(n) * dt_s
    force = []
    caps = list(chain)
    for ti in t:
        ring = chain_point(chain, start_depth_m + speed_m_s * min(float(ti), pull_s)) + side
        res = advance_armhole(st, caps, ring, params)
        force.append(0.0 if res is None else float(np.linalg.norm(res.force_on_gripper_n)))
    outcome, depth, depth_m = reduced_order_jacket_outcome(st, chain, end_depth_m, stuck_lag_m)
    return {"outcome": outcome, "depth": depth, "depth_m": depth_m, "t_s": t, "force_n": np.asarray(force)}


def compare_jacket_armhole(chain: tuple[BodyCapsule, ...], params: JacketParams, start_depth_m: float,
                           end_before_shoulder_m: float, lateral_offsets_m: tuple[float, ...] = (0.0,),
                           speed_m_s: float = 0.1, sleeve: FlexSleeve | None = None,
                           material: FlexMaterial | None = None, stuck_lag_m: float = 0.1, hold_s: float = 0.2,
                           timestep_s: float = 0.002, sample_every: int = 10, progress: bool = False
                           ) -> SleeveComparison:
    """Seed 003's right armhole from the user's hand to the shoulder: the flex armhole (a tube of the
    jacket's armhole radius and band width, hanging ``armhole_drop_m`` below the grippers, around the hand at
    ``start_depth_m``; :func:`~dressbot.garments.flex.sleeve.pull_sleeve_over_arm` with ``follow_chain``)
    and the reduced-order armhole (:func:`run_reduced_order_jacket`) moved along the arm chain's axis to
    ``end_before_shoulder_m`` before the shoulder, at each sideways path error of ``lateral_offsets_m``;
    rows as :func:`compare_tshirt_sleeve`'s."""
    sleeve = sleeve or FlexSleeve(armhole_radius_m=params.armhole_radius_m, length_m=params.armhole_band_m,
                                  hang_m=params.armhole_drop_m, n_around=12, n_along=4)
    material = material or replace(JACKET_SHELL, friction=params.friction_coefficient)
    end = sum(c.length_m for c in chain) - end_before_shoulder_m
    out = SleeveComparison()
    for off in tqdm(lateral_offsets_m, desc="flex armholes", unit="run", disable=not progress):
        t0 = time.perf_counter()
        run = pull_sleeve_over_arm(chain, start_depth_m, end, sleeve, material, params.friction_coefficient,
                                   speed_m_s=speed_m_s, hold_s=hold_s, timestep_s=timestep_s,
                                   sample_every=sample_every, stuck_lag_m=stuck_lag_m, lateral_m=off,
                                   follow_chain=True)
        out.wall_s += time.perf_counter() - t0
        out.sim_s += run.sim_s
        ro = run_reduced_order_jacket(params, chain, start_depth_m, end, speed_m_s, hold_s,
                                      sample_every * timestep_s, stuck_lag_m, off)
        flex_f = np.linalg.norm(np.asarray(run.grasp_force_n).reshape(-1, 3), axis=1)
        ro_f = np.interp(np.asarray(run.t_s), ro["t_s"], ro["force_n"]) if len(run.t_s) else np.zeros(0)
        rms = float(np.sqrt(np.mean((flex_f - ro_f) ** 2))) if flex_f.size else float("nan")
        out.rows.append({
            "lateral_m": float(off), "flex": run.outcome, "flex_depth": run.depth,
            "flex_rim_depth_m": round(run.rim_depth_m, 4), "reduced_order": ro["outcome"],
            "reduced_order_depth": ro["depth"], "reduced_order_depth_m": round(ro["depth_m"], 4),
            "agree": run.outcome == ro["outcome"] and run.depth == ro["depth"],
            "flex_grasp_force_p95_n": round(run.grasp_force_p95_n, 4),
            "reduced_order_force_p95_n": round(float(np.percentile(ro["force_n"], 95)), 4),
            "force_rms_diff_n": round(rms, 4), "flex_detail": run.detail,
            "flex_real_time_factor": round(run.real_time_factor, 3),
        })
    return out


__all__ = ["JACKET_SHELL", "Comparison", "OUTCOMES", "SleeveComparison", "compare_glove_entry",
           "compare_jacket_armhole", "compare_tshirt_sleeve", "reduced_order_jacket_outcome", "reduced_order_outcome",
           "reduced_order_sleeve_outcome", "run_reduced_order_jacket", "run_reduced_order_sleeve"]

"""Calibration of the reduced-order glove finger against flex cloth: opening compliance and friction.

The reduced-order rule (``garments.tube.ring_enters_tip``) lets an opening of radius ``r`` pass over a
fingertip of radius ``rho`` when its centre is within ``(r - rho) + c`` of the finger axis, where ``c`` is
the fabric's opening compliance: how far the opening's free rim gives way to a finger that meets it off
centre. Here ``c`` is measured: the lateral offset at which a flex opening, held at two grasp points like
seed 000's pulling, stops entering the tip is found by bisection, and ``c`` is that offset less
``r - rho``. The fit residual is half the final bisection bracket. The same search at several tilts shows
how the tilt changes the threshold (the reduced-order rule treats the tilt through the projected ellipse).

Catching band: beyond the entry threshold the flex rim first catches on the tip, then, farther off axis,
slides past beside the finger (``garments.tube.opening_at_tip``). A second bisection, between the entry
search's farthest ``caught`` and nearest ``slid_off`` runs, finds where catching stops; the band ``b`` is
that offset less the entry threshold (``GloveParams.opening_catch_band_m``).

Friction: the tube is dragged along the finger at three normal loads; the axial/normal force ratio at the
lightest load (where the whole tube slides) is the fabric-on-finger Coulomb coefficient, and the spread
over the heavier loads (where part of the stretchy tube sticks) is its residual.

Offsets are across the grasp line (``+y`` in :mod:`~dressbot.garments.flex.tube`), where the rim is free;
along the grasp line the grippers themselves fix the rim's extent.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import mujoco

from dressbot import __version__
from dressbot.garments.fitted import FIT_FILE_VERSION, FitProvenance, FittedConstant, GloveFit
from dressbot.garments.flex.tube import (
    FingerSpec,
    FlexMaterial,
    FlexRun,
    FlexTube,
    FrictionRun,
    drag_along_finger,
    pull_onto_tip,
)

#: version of the parameter file this module writes
PARAMETER_FILE_VERSION = FIT_FILE_VERSION
#: the reduced-order glove's hand-set values before calibration (issue 12; recorded in the parameter file):
#: the catching band was implicit -- a rigid ring caught until ``r + c + rho`` off the axis
HAND_SET = {"opening_compliance_m": 0.003, "opening_catch_band_m": 0.0, "friction_coefficient": 0.45}
#: glove finger inner radius / hand finger radius (``GloveParams.finger_radius_ratio``'s default)
GLOVE_FINGER_RADIUS_RATIO = 1.05


@dataclass
class ThresholdSearch:
    """Bisection of the lateral offset where entering stops, at one tilt."""

    tilt_deg: float
    #: largest offset that entered and smallest that did not [m] (the bracket)
    entered_m: float
    not_entered_m: float
    #: every run: (offset [m], outcome, 95th-percentile finger force [N])
    runs: list[tuple[float, str, float]] = field(default_factory=list)
    diverged: int = 0

    @property
    def threshold_m(self) -> float:
        return 0.5 * (self.entered_m + self.not_entered_m)

    @property
    def residual_m(self) -> float:
        return 0.5 * (self.not_entered_m - self.entered_m)


def entry_threshold(tube: FlexTube, material: FlexMaterial, finger: FingerSpec, tilt_rad: float = 0.0,
                    iterations: int = 5, max_offset_m: float | None = None, **pull: Any) -> ThresholdSearch:
    """Bisect the lateral offset [m] between a centred opening (which must enter) and ``max_offset_m``
    (default ``r + rho``: the rim clears the finger, which must not enter)."""
    hi = tube.radius_m + finger.radius_m if max_offset_m is None else max_offset_m
    search = ThresholdSearch(math.degrees(tilt_rad), 0.0, hi)

    def run(offset: float) -> FlexRun:
        r = pull_onto_tip(tube, material, finger, lateral_m=offset, tilt_rad=tilt_rad, **pull)
        search.runs.append((offset, r.outcome, round(r.force_p95_n, 4)))
        search.diverged += r.outcome == "diverged"
        return r

    lo_run = run(0.0)
    if lo_run.outcome != "entered":
        search.entered_m = search.not_entered_m = float("nan")
        return search
    lo = 0.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if run(mid).outcome == "entered":
            lo = mid
        else:
            hi = mid
    search.entered_m, search.not_entered_m = lo, hi
    return search


def catch_threshold(tube: FlexTube, material: FlexMaterial, finger: FingerSpec, entry: ThresholdSearch,
                    iterations: int = 5, **pull: Any) -> ThresholdSearch:
    """Bisect the lateral offset [m] where a rim that does not enter stops catching on the tip (``caught``
    -> ``slid_off``), starting from the runs of the entry search ``entry`` at the same tilt: between its
    farthest ``caught`` run and its nearest ``slid_off`` run beyond it (or ``r + rho``). A run that enters
    inside that bracket counts as holding (not sliding past). With no ``caught`` run in ``entry`` the
    catching band is narrower than the entry bracket: the bracket is the entry search's (band 0)."""
    tilt_rad = math.radians(entry.tilt_deg)
    hi = min((o for o, out, _ in entry.runs if out == "slid_off" and o > entry.entered_m),
             default=tube.radius_m + finger.radius_m)
    caught = [o for o, out, _ in entry.runs if out == "caught" and o < hi]
    search = ThresholdSearch(entry.tilt_deg, entry.entered_m, entry.not_entered_m)
    if not caught or not math.isfinite(entry.entered_m):
        return search
    lo = max(caught)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        r = pull_onto_tip(tube, material, finger, lateral_m=mid, tilt_rad=tilt_rad, **pull)
        search.runs.append((mid, r.outcome, round(r.force_p95_n, 4)))
        search.diverged += r.outcome == "diverged"
        if r.outcome in ("caught", "entered"):
            lo = mid
        else:
            hi = mid
    search.entered_m, search.not_entered_m = lo, hi  # here: the bracket of caught -> slid off
    return search


def friction_ratios(tube: FlexTube, material: FlexMaterial, finger: FingerSpec,
                    loads_m_s2: tuple[float, ...] = (10.0, 20.0, 40.0)) -> list[FrictionRun]:
    """Drag the tube along the finger at several normal loads (:func:`drag_along_finger`)."""
    return [drag_along_finger(tube, material, finger, g) for g in loads_m_s2]


@dataclass
class GloveCalibration:
    """The fitted opening compliance of a glove finger and what it was fitted from."""

    opening_compliance_m: float
    residual_m: float
    #: the catching band: the tilt-0 offset where the rim stops catching less the entry threshold, and its
    #: residual (the two bisection residuals combined)
    opening_catch_band_m: float
    catch_band_residual_m: float
    #: fabric-on-finger friction: axial / normal force while the whole tube slides (the lightest load)
    friction_coefficient: float
    #: spread of that ratio over the heavier loads (max - min): partial sticking of the stretchy tube
    friction_residual: float
    friction_runs: list[dict[str, float | str]]
    tube: dict[str, Any]
    material: dict[str, Any]
    finger: dict[str, Any]
    searches: list[dict[str, Any]]
    diverged: int
    version: int = PARAMETER_FILE_VERSION
    dressbot_version: str = __version__


def calibrate_glove(tube: FlexTube | None = None, material: FlexMaterial | None = None,
                    finger: FingerSpec | None = None, tilts_deg: tuple[float, ...] = (0.0, 15.0, 30.0),
                    iterations: int = 5) -> GloveCalibration:
    """Fit the glove finger's opening compliance ``c`` (the tilt-0 threshold less ``r - rho``) and report
    the thresholds at the other tilts.

    Defaults: the ring finger of ``humans.hand`` (radius 9.5 mm) and a glove finger whose inner radius is
    ``GloveParams.finger_radius_ratio`` (1.05) times it; the flex mesh is the fabric's mid-surface, so its
    radius is that plus half the fabric thickness. ``r`` in ``r - rho`` is the inner radius, as in the
    reduced-order model (which has no thickness).
    """
    material = material or FlexMaterial()
    finger = finger or FingerSpec()
    tube = tube or FlexTube(radius_m=GLOVE_FINGER_RADIUS_RATIO * finger.radius_m + 0.5 * material.thickness_m)
    searches = [entry_threshold(tube, material, finger, math.radians(t), iterations) for t in tilts_deg]
    catches = [catch_threshold(tube, material, finger, s, iterations) for s in searches]
    drags = friction_ratios(tube, material, finger)
    ratios = [d.ratio for d in drags if not d.diverged]
    s0, k0 = searches[0], catches[0]
    clearance = (tube.radius_m - 0.5 * material.thickness_m) - finger.radius_m  # inner radius - rho
    return GloveCalibration(
        opening_compliance_m=round(s0.threshold_m - clearance, 6), residual_m=round(s0.residual_m, 6),
        opening_catch_band_m=round(max(0.0, k0.threshold_m - s0.threshold_m), 6),
        catch_band_residual_m=round(math.hypot(s0.residual_m, k0.residual_m), 6),
        friction_coefficient=round(ratios[0], 4) if ratios else float("nan"),
        friction_residual=round(max(ratios) - min(ratios), 4) if ratios else float("nan"),
        friction_runs=[{"normal_n": round(d.normal_force_n, 5), "axial_n": round(d.axial_force_n, 5),
                        "ratio": round(d.ratio, 4), "diverged": d.diverged} for d in drags],
        tube=asdict(tube), material=asdict(material), finger=asdict(finger),
        searches=[{"tilt_deg": s.tilt_deg, "threshold_m": round(s.threshold_m, 6), "residual_m": round(s.residual_m, 6),
                   "catch_threshold_m": round(k.threshold_m, 6), "catch_residual_m": round(k.residual_m, 6),
                   "runs": s.runs + k.runs, "diverged": s.diverged + k.diverged}
                  for s, k in zip(searches, catches, strict=True)],
        diverged=sum(s.diverged + k.diverged for s, k in zip(searches, catches, strict=True))
        + sum(1 for d in drags if d.diverged))


def glove_fit(cal: GloveCalibration, command: str, date: str) -> GloveFit:
    """The parameter file's content for ``cal`` (hand-set values: the ones the fit replaced)."""
    n = f"{cal.tube['n_around']} x {cal.tube['n_along']} ({cal.tube['n_around'] * cal.tube['n_along']} vertices)"
    return GloveFit(
        version=PARAMETER_FILE_VERSION,
        provenance=FitProvenance(command=command, mesh=n, date=date, dressbot_version=cal.dressbot_version,
                                 mujoco_version=mujoco.__version__),
        opening_compliance_m=FittedConstant(cal.opening_compliance_m, cal.residual_m, HAND_SET["opening_compliance_m"]),
        opening_catch_band_m=FittedConstant(cal.opening_catch_band_m, cal.catch_band_residual_m,
                                            HAND_SET["opening_catch_band_m"]),
        friction_coefficient=FittedConstant(cal.friction_coefficient, cal.friction_residual,
                                            HAND_SET["friction_coefficient"]))


__all__ = ["GloveCalibration", "HAND_SET", "PARAMETER_FILE_VERSION", "ThresholdSearch", "calibrate_glove",
           "catch_threshold", "entry_threshold", "glove_fit"]

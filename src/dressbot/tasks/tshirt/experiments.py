"""Seed 001's experiments: the inclination sweep (Fig. 6), force profiles (Fig. 7) and the detector.

* Fig. 6 (§4.1): from the demonstrated posture, the inclination changes in 5 deg steps in both
  directions, 6 trials per angle, until the success rate reaches ~0 ("We stopped this experiment, once
  we noticed a huge degradation in success rate"). Angles are relative to the demonstrated posture.
* Fig. 7 (§4.2): mean force-norm profile of the successful and the failed trials (left arm).
* Detector: ROC of the peak filtered force norm against failure, a Youden threshold learned with
  2-fold cross-validation (folds by seed parity) and the detection delay from the failure onset.

Every sweep is run twice, on the development seeds (master seed 1) and on held-out seeds (master seed
:data:`HELD_OUT_SEED`, the same protocol and size; no choice in the code or its parameters was made by looking
at them), and both are reported side by side.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.checks import check_choice
from dressbot.core.io import write_json
from dressbot.experiments.runner import (
    TrialResult,
    TrialSpec,
    keep_pools,
    run_trials,
    success_summary,
    write_table,
)
from dressbot.tasks.remote import ROS
from dressbot.tasks.tshirt.detector import roc_curve, youden_threshold
from dressbot.tasks.tshirt.execution import run_trial
from dressbot.tasks.tshirt.system import GARMENT_MODELS, OrientationMode, TShirtScenario

log = logging.getLogger(__name__)

EXPERIMENT = "tshirt.fig6"
PROFILE_DECIMATION = 2  # store force profiles at 50 Hz
#: master seed of the development sweeps and of the held-out sweeps (trial seeds ``seed * 100003 + ...``)
DEV_SEED = 1
HELD_OUT_SEED = 1000


@dataclass(frozen=True)
class SweepConfig:
    """One sweep.

    Attributes:
        step_deg: inclination step [deg] (paper: 5).
        trials_per_angle: trials at each angle (paper: 6).
        max_deg: largest |relative inclination| tried [deg].
        stop_rate: a direction stops after the first angle whose success rate is <= this.
        orientation: orientation mode of the DMP execution.
        robot: ``"sim"`` (the MuJoCo Baxter, default), ``"kinematic"`` (ablation: the kinematic Baxter, same
            scene, camera, controllers and sensor model, no arm dynamics) or ``"ros"`` (against ``dressbot ros
            serve``; one worker).
        seed: master seed (:data:`DEV_SEED` for development, :data:`HELD_OUT_SEED` for the held-out trials).
        n_workers: processes.
        garment: the world's T-shirt, ``"reduced"`` or ``"flex"`` (``TShirtScenario.garment_model``).
    """

    step_deg: float = 5.0
    trials_per_angle: int = 6
    max_deg: float = 45.0
    stop_rate: float = 0.0
    orientation: OrientationMode = "demo"
    robot: str = "sim"
    seed: int = DEV_SEED
    n_workers: int = 2
    garment: str = "reduced"


#: "tiny": trials at 0 and +-10 deg, 2 each, development seeds only (tests); "quick": the paper's protocol
#: (6 trials per angle, 5 deg steps until success 0) on development and held-out seeds, + the kinematic
#: ablation (development and held-out); "full": as quick plus the quaternion-DMP sweep, up to +-60 deg.
PROFILES: dict[str, dict[str, Any]] = {
    "tiny": {"sweep": SweepConfig(step_deg=10.0, trials_per_angle=2, max_deg=10.0, n_workers=1),
             "orientation_comparison": False, "kinematic_ablation": False, "held_out": False},
    "quick": {"sweep": SweepConfig(), "orientation_comparison": False, "kinematic_ablation": True,
              "held_out": True},
    "full": {"sweep": SweepConfig(max_deg=60.0), "orientation_comparison": True, "kinematic_ablation": True,
             "held_out": True},
}


def trial_fn(spec: TrialSpec) -> TrialResult:
    """Top-level picklable trial: ``spec.params`` = {"relative_deg", "orientation", "robot"}, for a flex
    T-shirt ``"garment": "flex"``, and optionally ``"garment_params"``, a mapping of
    :class:`~dressbot.garments.tshirt.TShirtParams` fields to values that replace the defaults (the
    sensitivity sweeps of ``benchmarks/tshirt_sensitivity.py``; the teaching is re-run with them), and
    ``"teacher_params"``, the same for :class:`~dressbot.tasks.tshirt.teach.TeachParams` (how the teacher
    demonstrated, e.g. ``approach_pitch_deg``)."""
    rel = float(spec.params["relative_deg"])
    base = TShirtScenario()
    garment = replace(base.garment, **spec.params.get("garment_params", {}))
    teacher = replace(base.teacher, **spec.params.get("teacher_params", {}))
    sc = replace(base, inclination_deg=base.demo_inclination_deg + rel, orientation=spec.params["orientation"],
                 garment=garment, teacher=teacher, garment_model=spec.params.get("garment", "reduced"))
    o = run_trial(sc, spec.seed, backend=spec.params["robot"])
    k = PROFILE_DECIMATION
    peak = {a: float(np.max(o.force_norm_n[a])) for a in o.force_norm_n}
    return TrialResult(
        success=o.success,
        time_s=float(o.t_s[-1]),
        peak_force_n=peak,
        events=[(float(t), e, d) for t, e, d in o.events],
        metrics={
            "relative_deg": rel,
            "outcome": o.outcome,
            "depth_m": o.depth_m,
            "failure_onset_s": o.failure_onset_s,
            "landmark_error_m": o.landmark_error_m,
            "calibration_rms_m": o.calibration_rms_m,
            "tracking_error_m": o.tracking_error_m,
            "profile_dt_s": float(o.t_s[1] - o.t_s[0]) * k,
            "force_left_n": np.round(o.force_norm_n["left"][::k], 3).tolist(),
            "force_right_n": np.round(o.force_norm_n["right"][::k], 3).tolist(),
            **({"flex": o.flex} if o.flex else {}),
        },
    )


def sweep_specs(angles: list[float], cfg: SweepConfig) -> list[TrialSpec]:
    """The sweep's trials at ``angles`` (relative [deg]): ``cfg.trials_per_angle`` seeds each (what
    :func:`run_sweep` runs there; ``dressbot reproduce --profile full``'s flex subset reruns them)."""
    return _specs(angles, cfg)


def _specs(angles: list[float], cfg: SweepConfig) -> list[TrialSpec]:
    out = []
    for a in angles:
        for j in range(cfg.trials_per_angle):
            seed = cfg.seed * 100003 + int(round(a * 10)) * 101 + j
            params = {"relative_deg": a, "orientation": cfg.orientation, "robot": cfg.robot,
                      **({"garment": cfg.garment} if cfg.garment != "reduced" else {})}
            out.append(TrialSpec(EXPERIMENT, cfg.orientation, seed, params))
    return out


def run_sweep(cfg: SweepConfig, out_dir: Path, progress: bool = True) -> list[dict[str, Any]]:
    """Fig. 6 sweep outwards from the demonstrated posture in both directions until success ~0."""
    tag = "" if cfg.seed == DEV_SEED else ("_heldout" if cfg.seed == HELD_OUT_SEED else f"_seed{cfg.seed}")
    tag += "" if cfg.garment == "reduced" else f"_{cfg.garment}"
    stream = out_dir / (f"trials_{cfg.orientation}{tag}.jsonl" if cfg.robot == "sim"
                        else f"trials_{cfg.robot}_{cfg.orientation}{tag}.jsonl")
    records: list[dict[str, Any]] = []
    active = {+1: True, -1: True}
    k = 0
    while True:
        if k == 0:
            angles = [0.0]
        else:
            angles = [d * k * cfg.step_deg for d in (+1, -1) if active[d] and k * cfg.step_deg <= cfg.max_deg + 1e-9]
        if not angles:
            break
        recs = run_trials(trial_fn, _specs(angles, cfg), stream_path=stream, n_workers=cfg.n_workers,
                          desc=f"tshirt fig6 {cfg.robot} {cfg.orientation} seed {cfg.seed} +-{k * cfg.step_deg:g} deg",
                          progress=progress)
        records += recs
        if k > 0:
            for d in (+1, -1):
                group = [r for r in recs if np.sign(r["metrics"]["relative_deg"]) == d]
                if group and success_summary(group)["success_rate"] <= cfg.stop_rate:
                    active[d] = False
        k += 1
    return records


def fig6_summary(records: list[dict[str, Any]], trials_per_angle: int) -> dict[str, Any]:
    angles = sorted({float(r["metrics"]["relative_deg"]) for r in records})
    rates, cis = [], []
    for a in angles:
        s = success_summary([r for r in records if float(r["metrics"]["relative_deg"]) == a])
        rates.append(s["success_rate"])
        cis.append(s["ci95"])
    no_fail = [a for a, r in zip(angles, rates, strict=True) if r == 1.0]
    # contiguous range around 0 without any failure
    lo = hi = 0.0
    if 0.0 in no_fail:
        i0 = angles.index(0.0)
        i = i0
        while i + 1 < len(angles) and rates[i + 1] == 1.0:
            i += 1
        hi = angles[i]
        i = i0
        while i - 1 >= 0 and rates[i - 1] == 1.0:
            i -= 1
        lo = angles[i]
    outcomes: dict[str, int] = {}
    for r in records:
        for arm_out in r["metrics"]["outcome"].values():
            outcomes[arm_out] = outcomes.get(arm_out, 0) + 1
    return {
        "angles_deg": angles,
        "success_rate": rates,
        "ci95": cis,
        "trials_per_angle": trials_per_angle,
        "no_failure_range_deg": [lo, hi],
        "no_failure_span_deg": hi - lo,
        "arm_outcomes": outcomes,
    }


def fig7_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean filtered force-norm profiles (both robot arms) of successes and failures on a common time base.

    A trial ended early (a safety stop) leaves the mean when it ends: at each time the mean is over the trials
    of that label still running (``running_{label}``), and a label's profile ends with its longest trial
    (``t_s`` is the longest trial's time base). Before, every profile was cut to the shortest trial."""
    out: dict[str, Any] = {}
    dt = float(records[0]["metrics"]["profile_dt_s"]) if records else 0.02
    n = max(len(r["metrics"]["force_left_n"]) for r in records) if records else 0
    for label, ok in (("success", True), ("failure", False)):
        lengths = np.array([len(r["metrics"]["force_left_n"]) for r in records if r["success"] == ok], dtype=int)
        running = (lengths[None, :] > np.arange(lengths.max() if lengths.size else 0)[:, None]).sum(axis=1)
        out[f"running_{label}"] = running.tolist()
        for arm in ("left", "right"):
            prof = np.full((lengths.size, running.size), np.nan)
            for i, r in enumerate(x for x in records if x["success"] == ok):
                v = r["metrics"][f"force_{arm}_n"]
                prof[i, :len(v)] = v
            out[f"{label}_mean_{arm}_n"] = np.nanmean(prof, axis=0).round(3).tolist() if lengths.size else []
    out["t_s"] = (np.arange(n) * dt).round(3).tolist()
    out["n_success"] = sum(1 for r in records if r["success"])
    out["n_failure"] = sum(1 for r in records if not r["success"])
    peaks = {lab: [max(r["peak_force_n"].values()) for r in records if r["success"] == ok]
             for lab, ok in (("success", True), ("failure", False))}
    out["mean_peak_success_n"] = float(np.mean(peaks["success"])) if peaks["success"] else None
    out["mean_peak_failure_n"] = float(np.mean(peaks["failure"])) if peaks["failure"] else None
    return out


def _finite(x: float) -> float | None:
    """``x`` as a float, or None if it is NaN/inf (an AUC with only one class; strict JSON has no NaN)."""
    return float(x) if np.isfinite(x) else None


def _f2(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}"


#: arm outcomes that put no force on the gripper beyond the garment's own pull: the ring passed the hand
#: ("missed", seed 001 §5: "entirely missing") or never reached it ("approach")
NO_CONTACT_OUTCOMES = ("missed", "approach")


def no_force_signature(record: dict[str, Any]) -> bool:
    """A failed trial that a force detector cannot see: every failed arm "missed" the arm or is still in
    "approach", and no safety stop ended it (a stop means a force, robot-person contact, tripped the monitor)."""
    if record["success"] or any(e[1] == "safety_stop" for e in record["events"]):
        return False
    return all(o in (*NO_CONTACT_OUTCOMES, "success") for o in record["metrics"]["outcome"].values())


def detector_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """ROC/AUC of the peak filtered force, 2-fold CV threshold, detection delays."""
    scores = np.array([max(r["peak_force_n"].values()) for r in records])
    fail = np.array([not r["success"] for r in records])
    roc = roc_curve(scores, fail)
    force_visible = ~np.array([no_force_signature(r) for r in records])
    roc_vis = roc_curve(scores[force_visible], fail[force_visible]) if force_visible.any() else roc
    result: dict[str, Any] = {"auc": _finite(roc.auc), "auc_excluding_missed": _finite(roc_vis.auc),
                              "roc": {"fpr": roc.fpr.tolist(), "tpr": roc.tpr.tolist()},
                              "n_trials": int(len(records)), "n_failures": int(fail.sum()),
                              "n_without_force_signature": int((~force_visible).sum())}
    parity = np.array([r["seed"] % 2 for r in records])
    delays: list[float] = []
    tp = fp = fn = tn = 0
    thresholds = []
    for fold in (0, 1):
        train, test = parity != fold, parity == fold
        if len(set(fail[train])) < 2:
            continue
        thr = youden_threshold(scores[train], fail[train])
        thresholds.append(_finite(thr))  # inf (flag nothing: no threshold separates) is stored as null
        for i in np.flatnonzero(test):
            r = records[i]
            flagged = scores[i] > thr
            if fail[i]:
                tp += int(flagged)
                fn += int(not flagged)
                onset = r["metrics"]["failure_onset_s"]
                if flagged and onset is not None:
                    dt = float(r["metrics"]["profile_dt_s"])
                    trace = np.maximum(np.asarray(r["metrics"]["force_left_n"]),
                                       np.asarray(r["metrics"]["force_right_n"]))
                    idx = np.flatnonzero(trace > thr)
                    if idx.size:
                        delays.append(float(idx[0] * dt - onset))
            else:
                fp += int(flagged)
                tn += int(not flagged)
    result.update({
        "thresholds_n": thresholds,
        "tpr": tp / (tp + fn) if tp + fn else None,
        "fpr": fp / (fp + tn) if fp + tn else None,
        "median_delay_s": float(np.median(delays)) if delays else None,
        "delays_s": [round(d, 3) for d in delays],
    })
    return result


def plot_outputs(summary: dict[str, Any], out_dir: Path) -> list[tuple[Path, str]]:
    """fig6.png, fig7.png, roc.png under ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs: list[tuple[Path, str]] = []
    f6 = summary["fig6"]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(f6["angles_deg"], np.asarray(f6["success_rate"]) * 100, "o-", label="position DMP (seed 001)")
    if "fig6_quaternion" in summary:
        q = summary["fig6_quaternion"]
        ax.plot(q["angles_deg"], np.asarray(q["success_rate"]) * 100, "s--", label="+ quaternion DMP")
    ax.set_xlabel("inclination relative to the demonstration [deg]")
    ax.set_ylabel("success rate [%]")
    ax.set_title(f"Fig. 6: {f6['trials_per_angle']} trials per angle")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "fig6.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    figs.append((p, "Fig. 6: success rate vs. inclination relative to the demonstrated posture"))
    f7 = summary["fig7"]
    fig, ax = plt.subplots(figsize=(5, 3.2))
    t = np.asarray(f7["t_s"])
    # seed 001 plots the mannequin's left arm; facing the robot, that is the robot's right arm
    if f7["success_mean_right_n"]:  # a label's mean ends with its longest trial
        ax.plot(t[:len(f7["success_mean_right_n"])], f7["success_mean_right_n"], label=f"success (n={f7['n_success']})")
    if f7["failure_mean_right_n"]:  # a label's mean ends with its longest trial
        ax.plot(t[:len(f7["failure_mean_right_n"])], f7["failure_mean_right_n"], label=f"failure (n={f7['n_failure']})")
    ax.set_xlabel("time from the start of the clothing part [s]")
    ax.set_ylabel("median-filtered |F|, robot right arm [N]")
    ax.set_title("Fig. 7: mean force-norm profiles")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "fig7.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    figs.append((p, "Fig. 7: mean end-effector force norm of successful and failed trials (mannequin's left arm)"))
    det = summary["detector"]
    fig, ax = plt.subplots(figsize=(3.6, 3.4))
    ax.plot(det["roc"]["fpr"], det["roc"]["tpr"], "o-")
    ax.plot([0, 1], [0, 1], "k:", lw=0.8)
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title(f"detector ROC, AUC = {_f2(det['auc'])}")
    fig.tight_layout()
    p = out_dir / "roc.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    figs.append((p, "ROC of the peak median-filtered force norm as a failure detector"))
    return figs


def fig5_plot(out_dir: Path, relative_deg: float = 10.0, robot: str = "sim") -> tuple[Path, dict[str, Any]]:
    """Fig. 5: the noisy demonstration of the left arm and the DMP trajectories (reproduction and one
    generalisation to ``relative_deg``), x/y/z against time; returns the PNG and its numbers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dressbot.core.rng import substream
    from dressbot.tasks.tshirt.execution import perceive, skill_for, teaching_for
    from dressbot.tasks.tshirt.mannequin import Mannequin
    from dressbot.tasks.tshirt.scene import open_setup
    from dressbot.tasks.tshirt.system import generalise_start_goal, learn, reproduction_error

    sc = TShirtScenario()
    demo = teaching_for(sc, robot).demo
    skill = skill_for(sc, robot)
    t, P, _ = demo.clothing_part()
    dmp = skill.dmps["left"]
    rep = dmp.rollout(dt_s=float(np.median(np.diff(t))))
    inclination = sc.demo_inclination_deg + relative_deg
    if robot == ROS:  # the served scene at exactly that inclination (no placement jitter), world seed 0
        from dressbot.tasks.tshirt.remote import connect_tshirt

        rig, setup, _ = connect_tshirt(replace(sc, inclination_deg=inclination, inclination_jitter_deg=0.0), 0)
        close = rig.close
    else:
        setup = open_setup(robot, sc, inclination, 0)
        close = setup.robot.close
    try:
        lm = perceive(setup, sc, Mannequin(inclination, sc.mannequin), substream(0, "fig5_perception"))
    finally:
        close()
    x0, g = generalise_start_goal(skill, "left", lm.points)
    gen = dmp.rollout(x0=x0, g=g, dt_s=float(np.median(np.diff(t))))
    n = min(len(t), len(rep.t_s))
    fig, axes = plt.subplots(3, 1, figsize=(5.5, 5.5), sharex=True)
    for k, name in enumerate("xyz"):
        axes[k].plot(t, P["left"][:, k], color="tab:blue", lw=0.8, label="demonstration (recorded)")
        axes[k].plot(rep.t_s, rep.x[:, k], color="k", lw=1.0, ls="--", label="DMP, taught start/goal")
        axes[k].plot(gen.t_s, gen.x[:, k], color="tab:red", lw=1.2, label=f"DMP generalised, {relative_deg:+g} deg")
        axes[k].set_ylabel(f"{name} [m]")
        axes[k].grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time from the start of the clothing part [s]")
    axes[0].set_title("Fig. 5: left-arm trajectory")
    fig.tight_layout()
    path = out_dir / "fig5.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    err = np.linalg.norm(rep.x[:n] - P["left"][:n], axis=1)
    lstsq = reproduction_error(learn(demo, replace(sc.dmp, regression="least_squares")), demo)["left"]
    lwr = reproduction_error(learn(demo, replace(sc.dmp, regression="lwr")), demo)["left"]
    return path, {"reproduction_max_error_m": float(np.max(err)),
                  "reproduction_rms_error_m": float(np.sqrt(np.mean(err**2))),
                  "regression": sc.dmp.regression,
                  "lwr_rms_error_m": lwr.rms_m, "lwr_max_error_m": lwr.max_m,
                  "least_squares_rms_error_m": lstsq.rms_m, "least_squares_max_error_m": lstsq.max_m}


def _sweep_summary(records: list[dict[str, Any]], trials_per_angle: int) -> dict[str, Any]:
    """Fig. 6, the Fig. 7 peaks and the detector of one sweep (the held-out and ablation entries)."""
    f7 = fig7_summary(records)
    det = detector_summary(records)
    return {"fig6": fig6_summary(records, trials_per_angle),
            "fig7": {k: v for k, v in f7.items() if k.startswith(("n_", "mean_peak"))},
            "detector": {k: det[k] for k in ("auc", "auc_excluding_missed", "median_delay_s", "tpr", "fpr",
                                             "thresholds_n", "n_trials", "n_failures",
                                             "n_without_force_signature")}}


def run_bench(profile: str = "quick", out_dir: str | Path = "out/tshirt", progress: bool = True,
              robot: str = "sim", garment: str = "reduced") -> dict[str, Any]:
    """All experiments of the profile; writes JSON, trial tables, PNGs and comparison.md; returns the summary.

    ``robot``: ``"sim"`` (MuJoCo Baxter, default), ``"kinematic"`` or ``"ros"`` (every part against
    ``dressbot ros serve``: the demonstration taught over ROS, Fig. 5's perception in a served scene, the
    trials one after the other; no kinematic ablation). With ``"sim"`` the quick and full
    profiles also run the position-DMP sweep on the kinematic robot (``summary["fig6_kinematic"]``, ...), and
    both run the held-out seeds (``summary["held_out"]``, ``summary["held_out_kinematic"]``).

    ``garment``: the world's T-shirt of every trial (``"flex"``: MuJoCo flex sleeves, docs/cloth.md; no
    kinematic ablation then)."""
    check_choice(garment, "garment", GARMENT_MODELS)
    with keep_pools():
        return _run_bench(profile, Path(out_dir), progress, robot, garment)


def _sweeps(cfg_all: dict[str, Any], cfg: SweepConfig, robot: str) -> dict[str, SweepConfig]:
    """The profile's sweeps by summary role (``"dev"`` first)."""
    held = cfg_all.get("held_out", False)
    kin = robot == "sim" and cfg.garment == "reduced" and cfg_all.get("kinematic_ablation", False)
    kcfg = replace(cfg, robot="kinematic")
    sweeps = {"dev": cfg, "held_out": replace(cfg, seed=HELD_OUT_SEED) if held else None,
              "quaternion": replace(cfg, orientation="quaternion_dmp") if cfg_all["orientation_comparison"] else None,
              "kinematic": kcfg if kin else None,
              "kinematic_held_out": replace(kcfg, seed=HELD_OUT_SEED) if kin and held else None}
    return {k: v for k, v in sweeps.items() if v is not None}


def _run_bench(profile: str, out: Path, progress: bool, robot: str, garment: str = "reduced") -> dict[str, Any]:
    from concurrent.futures import ThreadPoolExecutor

    cfg_all = PROFILES[profile]
    out.mkdir(parents=True, exist_ok=True)
    cfg: SweepConfig = replace(cfg_all["sweep"], robot=robot, garment=garment)
    if robot == ROS:  # one ROS node per process, one served scene at a time: the trials one after the other
        cfg = replace(cfg, n_workers=1)
    # the sweeps are independent (own seeds, own trial streams): they run at the same time on the one pool,
    # so a sweep step waiting for its slowest trial leaves the workers to the other sweeps
    # and Fig. 5 is drawn here meanwhile (all one after the other when the trials run in this process)
    sweeps = _sweeps(cfg_all, cfg, robot)
    in_process = cfg.n_workers <= 1
    with ThreadPoolExecutor(max_workers=1 if in_process else len(sweeps)) as threads:
        futs = {k: threads.submit(run_sweep, c, out, progress) for k, c in sweeps.items()}
        if not in_process:
            f5_path, fig5 = fig5_plot(out, robot=robot)
        swept = {k: f.result() for k, f in futs.items()}
    if in_process:
        f5_path, fig5 = fig5_plot(out, robot=robot)
    recs = swept["dev"]
    summary: dict[str, Any] = {
        "profile": profile,
        "robot": robot,
        **({"garment": garment} if garment != "reduced" else {}),
        "fig6": fig6_summary(recs, cfg.trials_per_angle),
        "fig7": fig7_summary(recs),
        "detector": detector_summary(recs),
    }
    if garment != "reduced":  # flex cloth: trials whose cloth diverged (docs/cloth.md, "Stability")
        summary["diverged"] = {k: sum(1 for r in rs if r["metrics"].get("flex", {}).get("diverged"))
                               for k, rs in swept.items()}
    write_table([_flat(r) for r in recs], out / "trials.csv")
    if "held_out" in swept:
        hrecs = swept["held_out"]
        summary["held_out"] = _sweep_summary(hrecs, cfg.trials_per_angle)
        write_table([_flat(r) for r in hrecs], out / "trials_heldout.csv")
    if "quaternion" in swept:
        qrecs = swept["quaternion"]
        summary["fig6_quaternion"] = fig6_summary(qrecs, cfg.trials_per_angle)
        write_table([_flat(r) for r in qrecs], out / "trials_quaternion.csv")
    if "kinematic" in swept:
        krecs = swept["kinematic"]
        k = _sweep_summary(krecs, cfg.trials_per_angle)
        summary["fig6_kinematic"], summary["fig7_kinematic"], summary["detector_kinematic"] = (
            k["fig6"], k["fig7"], k["detector"])
        write_table([_flat(r) for r in krecs], out / "trials_kinematic.csv")
        if "kinematic_held_out" in swept:
            khrecs = swept["kinematic_held_out"]
            summary["held_out_kinematic"] = _sweep_summary(khrecs, cfg.trials_per_angle)
            write_table([_flat(r) for r in khrecs], out / "trials_kinematic_heldout.csv")
    summary["perception"] = {
        "median_landmark_error_m": float(np.median([r["metrics"]["landmark_error_m"] for r in recs])),
        "median_calibration_rms_m": float(np.median([r["metrics"]["calibration_rms_m"] for r in recs])),
        "median_tracking_error_m": float(np.median([r["metrics"].get("tracking_error_m", 0.0) for r in recs])),
        "max_tracking_error_m": float(np.max([r["metrics"].get("tracking_error_m", 0.0) for r in recs])),
    }
    figs = [str(p) for p, _ in plot_outputs(summary, out)]
    summary["fig5"] = fig5
    summary["figures"] = [*figs, str(f5_path)]
    write_json(out / "summary.json", summary)
    (out / "comparison.md").write_text(comparison_markdown(summary), encoding="utf-8")
    return summary


def _flat(r: dict[str, Any]) -> dict[str, Any]:
    m = dict(r["metrics"])
    m.pop("force_left_n", None)
    m.pop("force_right_n", None)
    return {"trial_id": r["trial_id"], "seed": r["seed"], "method": r["method"], "success": r["success"],
            "peak_force_n": r["peak_force_n"], **m}


def comparison_rows(summary: dict[str, Any]) -> list[tuple[str, str, str, float | None, str]]:
    """(quantity, paper, ours, ours_value, note) rows shared by comparison.md and the report."""
    f6, f7, det = summary["fig6"], summary["fig7"], summary["detector"]
    lo, hi = f6["no_failure_range_deg"]
    zero = [a for a, r in zip(f6["angles_deg"], f6["success_rate"], strict=True) if r == 0.0]
    rows = [
        ("Fig. 6: inclination range with no failure", "20 deg", f"{hi - lo:g} deg ({lo:+g} to {hi:+g})",
         float(hi - lo), "6 trials per angle, 5 deg steps; range relative to the demonstrated posture"),
        ("Fig. 6: success declines to 0 further away", "yes",
         "yes, 0 at " + ", ".join(f"{a:+g}" for a in zero) + " deg" if zero else "not within the sweep",
         None, "failure modes: " + ", ".join(f"{k} {v}" for k, v in sorted(f6["arm_outcomes"].items()))),
        ("Fig. 7: failure forces much higher than success", "yes (qualitative)",
         f"mean peak {f7['mean_peak_success_n']:.1f} N vs {f7['mean_peak_failure_n']:.1f} N"
         if f7["mean_peak_failure_n"] is not None and f7["mean_peak_success_n"] is not None else "n/a",
         f7["mean_peak_failure_n"], "median-filtered force norm, peak per trial over both arms"),
        ("Force detector AUC (all failures)", "not reported", _f2(det["auc"]), det["auc"],
         "a missed sleeve produces no force, so it cannot be detected by force (seed 001 §5 says the same)"),
        ("Force detector median delay", "not reported",
         f"{det['median_delay_s']:.2f} s" if det["median_delay_s"] is not None else "n/a", det["median_delay_s"],
         "from the mechanical onset (catch/stick) to the first filtered sample above the CV threshold"),
    ]
    if "fig5" in summary:
        f5 = summary["fig5"]
        rows.insert(0, ("Fig. 5: DMP trajectory follows the noisy demonstration, smoother", "yes (qualitative)",
                        f"RMS {f5['reproduction_rms_error_m'] * 1000:.1f} mm from the recording "
                        f"({f5.get('regression', 'least_squares')})",
                        f5["reproduction_rms_error_m"], "recording noise 2 mm per axis; left arm, taught start/goal"
                        + (f"; LWR {f5['lwr_rms_error_m'] * 1000:.1f} mm, least squares "
                           f"{f5['least_squares_rms_error_m'] * 1000:.1f} mm" if "lwr_rms_error_m" in f5 else "")))
    if "held_out" in summary:
        h6, hd = summary["held_out"]["fig6"], summary["held_out"]["detector"]
        hlo, hhi = h6["no_failure_range_deg"]
        rows.append(("Held-out seeds: range with no failure / detector AUC", "20 deg / not reported",
                     f"{hhi - hlo:g} deg ({hlo:+g} to {hhi:+g}); AUC {_f2(hd['auc'])}", float(hhi - hlo),
                     f"same protocol, master seed {HELD_OUT_SEED} (development: {DEV_SEED})"))
    if "fig6_kinematic" in summary:
        k6, kd = summary["fig6_kinematic"], summary["detector_kinematic"]
        klo, khi = k6["no_failure_range_deg"]
        rows.append(("Ablation, kinematic robot: range with no failure / detector AUC", "-",
                     f"{khi - klo:g} deg ({klo:+g} to {khi:+g}); AUC {_f2(kd['auc'])}", float(khi - klo),
                     "same task code on the kinematic Baxter: no arm dynamics; same camera, controllers, sensor"))
    if "held_out_kinematic" in summary:
        k6, kd = summary["held_out_kinematic"]["fig6"], summary["held_out_kinematic"]["detector"]
        klo, khi = k6["no_failure_range_deg"]
        rows.append(("Ablation, kinematic robot, held-out seeds: range with no failure / detector AUC", "-",
                     f"{khi - klo:g} deg ({klo:+g} to {khi:+g}); AUC {_f2(kd['auc'])}", float(khi - klo),
                     f"master seed {HELD_OUT_SEED}"))
    if "fig6_quaternion" in summary:
        q = summary["fig6_quaternion"]
        qlo, qhi = q["no_failure_range_deg"]
        rows.append(("Orientation (quaternion) DMP: range with no failure", "future work (§5)",
                     f"{qhi - qlo:g} deg ({qlo:+g} to {qhi:+g})", float(qhi - qlo),
                     "goal orientation rotated with the perceived arm direction"))
    return rows


def comparison_markdown(summary: dict[str, Any]) -> str:
    lines = ["# T-shirt dressing with DMPs (seed 001): ours vs. the paper", "",
             "| quantity | paper | ours | note |", "|---|---|---|---|"]
    for q, p, o, _, n in comparison_rows(summary):
        lines.append(f"| {q} | {p} | {o} | {n} |")
    f6 = summary["fig6"]
    lines += ["", "Success rate per relative inclination:", "",
              "| angle [deg] | " + " | ".join(f"{a:+g}" for a in f6["angles_deg"]) + " |",
              "|---|" + "---|" * len(f6["angles_deg"]),
              "| success | " + " | ".join(f"{r:.2f}" for r in f6["success_rate"]) + " |", ""]
    groups = {"fig6_quaternion": ("+ quaternion DMP", summary.get("fig6_quaternion")),
              "held_out": ("held-out seeds", summary.get("held_out", {}).get("fig6")),
              "fig6_kinematic": ("kinematic robot", summary.get("fig6_kinematic")),
              "held_out_kinematic": ("kinematic robot, held-out seeds",
                                     summary.get("held_out_kinematic", {}).get("fig6"))}
    for label, g in groups.values():
        if g is not None:
            lines += [f"{label}:", "", "| angle [deg] | " + " | ".join(f"{a:+g}" for a in g["angles_deg"]) + " |",
                      "|---|" + "---|" * len(g["angles_deg"]),
                      "| success | " + " | ".join(f"{r:.2f}" for r in g["success_rate"]) + " |", ""]
    return "\n".join(lines)

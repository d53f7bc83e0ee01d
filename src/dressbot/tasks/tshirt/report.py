"""``dressbot reproduce`` integration: the seed 001 section of the report."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.experiments.filmstrip import ExternalView, FilmstripConfig
from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection
from dressbot.tasks.tshirt.experiments import PROFILES, comparison_rows, run_bench

TITLE = "Robotic cloth manipulation for clothing assistance using DMPs (seed 001)"
#: the scene pictures of ``dressbot tshirt run``: Baxter, the mannequin and both armholes, from the
#: mannequin's left-front
FILMSTRIP = FilmstripConfig(ExternalView(lookat=(0.75, 0.0, 1.1), distance_m=1.8, azimuth_deg=150.0,
                                         elevation_deg=-20.0), interval_s=0.25)
ARM_COLOURS = {"left": "tab:blue", "right": "tab:orange"}


def phase_labeller(reach_s: float, events: list[tuple[float, str, str]],
                   detected_s: float | None) -> Callable[[float], str]:
    """Frame labels of a trial: the phase (reach, DMP clothing, back off) and the armholes' last events.

    Args:
        reach_s: end of the reaching part = start of the clothing part [s] (trial time = world time).
        events: the trial's events (``TrialOutcome.events``, world time [s]).
        detected_s: detection time from the start of the clothing part [s], or None.
    """
    marks = sorted((t, n.replace("_", " ")) for t, n, _ in events if n.startswith(("left_", "right_")))

    def label_at(t: float) -> str:
        if detected_s is not None and t >= reach_s + detected_s:
            phase = "failure detected: back off"
        elif t < reach_s:
            phase = "reach the fingers (position control)"
        else:
            phase = "DMP clothing trajectory"
        last: dict[str, str] = {}
        for te, what in marks:
            if te <= t + 1e-9:
                last[what.split(" ")[0]] = what
        return phase + ("; " + ", ".join(last[a] for a in sorted(last)) if last else "")

    return label_at


def trajectory_plot(skill: Any, outcome: Any, path: Path, demo: Any = None, title: str = "") -> Path:
    """One 3-D plot per arm: the demonstration's clothing part (recorded, noisy), the DMP rollout with the
    taught start and goal, and (``outcome`` not None) a trial's executed gripper path (tracking the DMP
    generalised to the perceived wrist and shoulder), robot base frame [m]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(9.5, 4.6))
    for k, arm in enumerate(("left", "right")):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        dmp = skill.dmps[arm]
        dt = float(np.median(np.diff(skill.t_s))) if len(skill.t_s) > 1 else 0.01
        roll = dmp.rollout(dt_s=dt).x
        if demo is not None:
            _, P, _ = demo.clothing_part()
            ax.plot(*P[arm].T, color="0.55", lw=0.8, label="demonstration (recorded, noisy)")
        ax.plot(*roll.T, color="k", lw=1.3, ls="--", label="DMP rollout, taught start/goal")
        tips = np.asarray(outcome.p_tip[arm]) if outcome is not None else np.zeros((0, 3))
        if len(tips):
            back = ",\nthen the back-off" if outcome is not None and outcome.detected_s is not None else ""
            ax.plot(*tips.T, color=ARM_COLOURS[arm], lw=1.8,
                    label=f"this trial: DMP generalised to the\nperceived wrist/shoulder (executed path{back})")
            ax.scatter(*tips[0], color=ARM_COLOURS[arm], marker="o", s=18)
            ax.scatter(*tips[-1], color=ARM_COLOURS[arm], marker="x", s=30)
        ax.scatter(*roll[0], color="k", marker="o", s=14)
        ax.scatter(*roll[-1], color="k", marker="x", s=24)
        for lm_name, marker in (("wrist", "^"), ("shoulder", "s")):
            if arm in skill.landmarks and lm_name in skill.landmarks[arm]:
                ax.scatter(*np.asarray(skill.landmarks[arm][lm_name]), color="tab:green", marker=marker, s=22,
                           label=f"taught {lm_name} (perceived at the demonstration)")
        ax.set_xlabel("x [m]", fontsize=7)
        ax.set_ylabel("y [m]", fontsize=7)
        ax.set_zlabel("z [m]", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_title(f"robot {arm} arm (o start, x end)", fontsize=8)
        if k == 0:
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.0, 1.02))
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def force_profile_plot(outcome: Any, path: Path, threshold_n: float | None, title: str = "") -> Path:
    """Force norm at each gripper over the clothing part: the median-filtered joint-torque estimate (what
    the detector reads) and the armhole's true force, with the detector's threshold, the detection time
    and the failure's mechanical onset."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.4))
    t = np.asarray(outcome.t_s)
    for arm in ("left", "right"):
        ax.plot(t, outcome.force_norm_n[arm], color=ARM_COLOURS[arm], lw=1.0,
                label=f"robot {arm} arm: estimate, median filtered (detector input)")
        ax.plot(t, outcome.force_true_n[arm], color=ARM_COLOURS[arm], lw=1.0, ls=":",
                label=f"robot {arm} arm: true armhole force (simulator)")
    if threshold_n is not None:
        ax.axhline(threshold_n, color="r", ls="--", lw=0.9, label=f"detector threshold ({threshold_n:g} N)")
    else:
        ax.text(0.99, 0.95, "detector off (dressbot tshirt run --detect N arms it)", transform=ax.transAxes,
                fontsize=7, va="top", ha="right", color="r")
    if outcome.detected_s is not None:
        ax.axvline(outcome.detected_s, color="r", lw=1.2, label=f"detected at {outcome.detected_s:.2f} s")
    if outcome.failure_onset_s is not None:
        ax.axvline(outcome.failure_onset_s, color="0.3", lw=1.0, ls="-.",
                   label=f"failure onset (catch/stick) {outcome.failure_onset_s:.2f} s")
    ax.set_xlabel("time from the start of the clothing part [s]")
    ax.set_ylabel("end-effector force norm [N]")
    left = min(0.0, outcome.failure_onset_s - 0.1) if outcome.failure_onset_s is not None else 0.0
    if left < 0.0:  # the failure began during the reach: before the recorded profile starts
        ax.axvspan(left, 0.0, color="0.9", lw=0)
        ax.text(left + 0.02, 0.5, "reach (not recorded)", rotation=90, fontsize=6, transform=ax.get_xaxis_transform())
    ax.set_xlim(left, max(float(t[-1]) if len(t) else 1.0, 1e-3))
    ax.legend(fontsize=6.5, loc="upper left", framealpha=0.9)
    ax.grid(alpha=0.3)
    ax.set_title(title or "force profile (seed 001, Fig. 7 style)", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def scene_figures(out_dir: Path) -> list[tuple[Path, str]]:
    """Filmstrips of one successful and one failed Fig. 6 trial (position DMPs, development seeds), re-run
    from the sweep's trial stream with the scene recorded."""
    from dressbot.experiments.filmstrip import pick_success_failure, trial_filmstrip
    from dressbot.experiments.runner import TrialSpec, load_records
    from dressbot.tasks.tshirt.experiments import trial_fn
    from dressbot.tasks.tshirt.system import TShirtScenario

    records = load_records(out_dir / "trials_demo.jsonl")
    ok, bad = pick_success_failure(records, lambda r: r.get("params", {}).get("robot") == "sim")
    reach_s = TShirtScenario().reach_s
    out: list[tuple[Path, str]] = []
    for kind, r in (("success", ok), ("failure", bad)):
        if r is None:
            continue
        spec = TrialSpec(r["experiment"], r["method"], int(r["seed"]), dict(r["params"]))
        rel = float(spec.params["relative_deg"])

        def run(rec: Any, spec: TrialSpec = spec, rel: float = rel) -> tuple[str, str]:
            res = trial_fn(spec)
            rec.relabel(phase_labeller(reach_s, [(float(t), str(n), str(d)) for t, n, d in res.events], None))
            outcome = res.metrics["outcome"]
            ending = "success" if res.success else "failure: " + ", ".join(f"{a} {v}" for a, v in outcome.items())
            return ending, f"Fig. 6 trial at {rel:+g} deg from the demonstration, seed {spec.seed}: scene"

        fig = trial_filmstrip(run, FILMSTRIP, out_dir / f"scene_{kind}.png",
                              f"T-shirt, {rel:+g} deg, seed {spec.seed}")
        if fig is not None:
            out.append(fig)
    return out


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the profile's experiments into ``out_dir`` and return the report section.

    Profiles (MuJoCo Baxter): "tiny" (2 trials at 0 and +-10 deg; for tests), "quick" (the paper's
    protocol: 6 trials per angle, 5 deg steps until success ~0, on development and held-out seeds, plus the
    kinematic-robot ablation on both), "full" (as quick up to +-60 deg, plus the quaternion-DMP sweep).
    """
    summary = run_bench(profile, out_dir, progress)
    scenes = scene_figures(Path(out_dir))
    rows = [ComparisonRow(q, p, o, v, n) for q, p, o, v, n in comparison_rows(summary)]
    figs = [*scenes, *((Path(f), cap) for f, cap in zip(summary["figures"], (
        "Fig. 6: success rate vs. inclination relative to the demonstrated posture",
        "Fig. 7: mean force norm of successful and failed trials (mannequin's left arm = robot right arm)",
        "ROC of the peak median-filtered force norm as failure detector",
        "Fig. 5: noisy left-arm demonstration and the DMP trajectories (taught and generalised start/goal)"),
        strict=False))]
    f6 = summary["fig6"]
    lo, hi = f6["no_failure_range_deg"]
    discussion = [
        f"The position DMPs never failed from {lo:+g} to {hi:+g} deg around the demonstrated posture; the "
        "paper reports a 20 deg range. Failures arise from the translation-only generalisation: the start "
        "and goal follow the perceived wrist and shoulder, but the shape and the orientation (seed 001 keeps "
        "the taught one; the teacher held the gripper pitched 5 deg down from the level arm) of the taught "
        "path are not rotated with the arm. On lowered arms the armhole meets the fingertips off-axis and "
        "tilted (missing the arm, or caught on the fingers); on raised arms the path starts low against the "
        "raised hand and Baxter's gripper and wrist touch the mannequin, which the safety monitor stops (the "
        "mannequin collides; contact force enters the sensed wrench).",
        "Trials run on the MuJoCo Baxter through the robot protocol: the demonstration is recorded from the "
        "arms (the scripted teacher guides the grippers while the armholes push back), the wrist and shoulder "
        "are clicked in the rendered Kinect v2-like depth image and mapped by Horn's calibration, both arms "
        "execute the reach (joint-space position move) and the generalised DMPs with the weighted "
        "resolved-rate controller, and the detector reads the arm's joint-torque-based wrench estimate. The "
        "garment is the reduced-order armhole model of dressbot.garments.tshirt, stepped by the world from "
        "the grippers' poses. The mannequin (5th-percentile female, arms splayed 20 deg) is placed so that "
        "the clothing path is inside Baxter's dexterous workspace. The same task code runs on the kinematic "
        "Baxter for the ablation; held-out seeds are reported beside the development seeds.",
    ]
    sweep = PROFILES[profile]["sweep"]
    return ReportSection(
        key="tshirt",
        title=TITLE,
        summary={k: v for k, v in summary.items()
                 if k in ("fig5", "fig6", "fig7", "detector", "fig6_quaternion", "held_out")},
        rows=rows,
        figures=figs,
        parameters={"profile": profile, "trials_per_angle": sweep.trials_per_angle, "step_deg": sweep.step_deg,
                    "max_deg": sweep.max_deg, "seed": sweep.seed, "perception": summary["perception"]},
        discussion=discussion,
    )

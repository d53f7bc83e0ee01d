"""``dressbot reproduce`` integration: the seed 001 section of the report."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection
from dressbot.tasks.tshirt.experiments import PROFILES, comparison_rows, run_bench

TITLE = "Robotic cloth manipulation for clothing assistance using DMPs (seed 001)"


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the profile's experiments into ``out_dir`` and return the report section.

    Profiles (MuJoCo Baxter): "tiny" (2 trials at 0 and +-10 deg; for tests), "quick" (the paper's
    protocol: 6 trials per angle, 5 deg steps until success ~0, on development and held-out seeds, plus the
    kinematic-robot ablation on both), "full" (as quick up to +-60 deg, plus the quaternion-DMP sweep).
    """
    summary = run_bench(profile, out_dir, progress)
    rows = [ComparisonRow(q, p, o, v, n) for q, p, o, v, n in comparison_rows(summary)]
    figs = [(Path(f), cap) for f, cap in zip(summary["figures"], (
        "Fig. 6: success rate vs. inclination relative to the demonstrated posture",
        "Fig. 7: mean force norm of successful and failed trials (mannequin's left arm = robot right arm)",
        "ROC of the peak median-filtered force norm as failure detector",
        "Fig. 5: noisy left-arm demonstration and the DMP trajectories (taught and generalised start/goal)"),
        strict=False)]
    f6 = summary["fig6"]
    lo, hi = f6["no_failure_range_deg"]
    discussion = [
        f"The position DMPs never failed from {lo:+g} to {hi:+g} deg around the demonstrated posture; the "
        "paper reports a 20 deg range. Failures arise from the translation-only generalisation: the start "
        "and goal follow the perceived wrist and shoulder, but the shape (and, in the paper's variant, the "
        "orientation) of the taught path is not rotated with the arm, so the armhole meets the fingertips "
        "off-axis (caught on the fingers or missing the arm) once the arm is tilted far enough.",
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

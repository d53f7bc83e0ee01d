"""``dressbot reproduce`` integration: the seed 001 section of the report."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection
from dressbot.tasks.tshirt.experiments import PROFILES, comparison_rows, run_bench

TITLE = "Robotic cloth manipulation for clothing assistance using DMPs (seed 001)"


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the profile's experiments into ``out_dir`` and return the report section.

    Profiles: "tiny" (2 trials per angle, 10 deg steps, +-20 deg; for tests), "quick" (the paper's
    protocol: 6 trials per angle, 5 deg steps until success ~0, plus the quaternion-DMP sweep), "full"
    (as quick, sweep up to +-60 deg).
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
        "The robot is kinematic in this version (the gripper follows the commanded pose); the garment is "
        "the reduced-order armhole model of dressbot.garments.tshirt; the Kinect depth is ray-cast "
        "against the mannequin's capsules.",
    ]
    sweep = PROFILES[profile]["sweep"]
    return ReportSection(
        key="tshirt",
        title=TITLE,
        summary={k: v for k, v in summary.items() if k in ("fig5", "fig6", "fig7", "detector", "fig6_quaternion")},
        rows=rows,
        figures=figs,
        parameters={"profile": profile, "trials_per_angle": sweep.trials_per_angle, "step_deg": sweep.step_deg,
                    "max_deg": sweep.max_deg, "seed": sweep.seed, "perception": summary["perception"]},
        discussion=discussion,
    )

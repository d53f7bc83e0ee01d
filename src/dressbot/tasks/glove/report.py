"""The glove section of ``dressbot reproduce`` and the plots of ``dressbot glove run``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection


def contact_sheet(frames: list[tuple[str, Any]], path: Path) -> Path:
    """One rendered frame per primitive, labelled, in a grid (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(frames))
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (label, img) in zip(axes.ravel(), frames, strict=False):
        ax.imshow(np.asarray(img))
        ax.set_title(label, fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def force_plot(log: Any, path: Path) -> Path:
    """True end-effector force magnitudes over the trial, with the 5 N caught and 15 N safety lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(log.t_s, log.force_left_n, label="left")
    ax.plot(log.t_s, log.force_right_n, label="right")
    ax.axhline(5.0, color="k", ls="--", lw=0.8, label="caught (5 N)")
    ax.axhline(15.0, color="r", ls=":", lw=0.8, label="safety (15 N)")
    for t, name, detail in log.events:
        if name == "select":
            ax.axvline(t, color="0.7", lw=0.6)
            ax.text(t, ax.get_ylim()[1] * 0.95, detail.split(" on ")[0], rotation=90, fontsize=6, va="top")
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("|F| [N]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the glove experiments at ``profile`` and return the report section."""
    from dataclasses import asdict

    from dressbot.tasks.glove.experiments import PROFILES, comparison_rows, run_bench

    plan = PROFILES[profile]
    summary, _, figs = run_bench(plan, Path(out_dir), progress=progress)
    rows = [ComparisonRow(q, p, o, v, note) for q, p, o, v, note in comparison_rows(summary)]
    fig4 = summary["fig4"]
    exceed = sum(v["exceeds_misplaced"] for v in fig4.values())
    exceed_needed = sum(v["exceeds_not_around"] for v in fig4.values())
    valid = sum(v["valid_trials"] for v in fig4.values())
    discussion = [
        "Simulated with dressbot's reduced-order glove mechanics on the MuJoCo Baxter (eq. (3) joint "
        "velocities through the SafetyMonitor, whose 15 N force limit is baseline 1's stop; joint-torque "
        "wrench estimate with the 0.5 N deadband). Perception segments the rendered painted glove in the "
        "torso camera's RGB-D image. The kinematic dual arm (`--robot kinematic`) is kept as an ablation.",
        f"Fig. 4: over {valid} valid trials, {exceed} needed more base-to-tip actions than misplaced fingers "
        f"and {exceed_needed} more than glove fingers not around their targets (with one misplaced finger the "
        "displaced neighbour's glove finger hangs free and may need its own base-to-tip).",
    ]
    return ReportSection(key="glove", title="Bi-manual glove dressing (seed 000)", summary=summary, rows=rows,
                         figures=figs, parameters={"profile": profile, **asdict(plan)}, discussion=discussion)

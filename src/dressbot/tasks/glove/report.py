"""The glove section of ``dressbot reproduce`` and the plots of ``dressbot glove run``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dressbot.experiments.filmstrip import ExternalView, FilmstripConfig, SceneRecorder, palette_png
from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection

#: the scene pictures of ``dressbot glove run``: a view from the fingertips' side, below the grippers, so
#: the wrist, the glove and both grasps stay visible (the torso camera looks down past the grippers)
FILMSTRIP = FilmstripConfig(ExternalView(lookat=(0.66, 0.0, 0.97), distance_m=0.7, azimuth_deg=60.0,
                                         elevation_deg=-25.0), interval_s=0.5)
#: the glove's grasps on Baxter's arms (see ``tasks.glove.backend``)
GRASP_OF_BAXTER_ARM = {"right": "left", "left": "right"}


def primitive_label(name: str, detail: str) -> str | None:
    """The primitive an event starts (``select`` events: "pulling on wrist"), for frame labels."""
    if name == "select":
        return detail.split(":")[0]
    if name in ("safety_stop", "perception_failed"):
        return name.replace("_", " ")
    return None


def ranking(reason: str) -> list[tuple[str, float]] | None:
    """Algorithm 1's candidates, largest misalignment ``F`` first, from a selection's reason
    (``Selection.reason``: "largest misalignment F among thumb: F=18px, middle: F=67px"); None when a single
    action was valid."""
    import re

    if "among" not in reason:
        return None
    found = [(n, float(v)) for n, v in re.findall(r"(\w+): F=(-?[\d.]+|nan|inf)px", reason.split("among", 1)[1])]
    return sorted(found, key=lambda c: -c[1]) or None


def primitive_frames(rec: SceneRecorder, events: list[tuple[float, str, str]]) -> list[tuple[str, Any]]:
    """One rendered frame (external view beside the torso camera) at the start of every primitive and at
    the end, labelled with time and primitive, for :func:`contact_sheet`."""
    if not rec.samples:
        return []
    times = np.array([s.time_s for s in rec.samples])
    marks = [(t, d.split(":")[0]) for t, n, d in events if n == "select"]
    idx = [int(np.argmin(np.abs(times - t))) for t, _ in marks] + [len(times) - 1]
    labels = [f"t={times[i]:.1f} s: {name}" for i, (_, name) in zip(idx, marks, strict=False)] + [
        f"t={times[-1]:.1f} s: end"]
    out = []
    for label, frame in zip(labels, rec.render(idx), strict=True):
        imgs = list(frame.images.values())
        out.append((label, np.concatenate(imgs, axis=1) if len({i.shape[0] for i in imgs}) == 1 else imgs[0]))
    return out


def _topology_rows(contains: list[list[int]]) -> list[tuple[str, str, str]]:
    """(glove finger, what is in it, colour) per glove finger: green = its own hand finger, red =
    another finger (misplaced) or two fingers, grey = empty."""
    from dressbot.garments.glove import FINGER_NAMES

    rows = []
    for i, c in enumerate(contains[:len(FINGER_NAMES)]):
        what = " + ".join(FINGER_NAMES[j] for j in c) if c else "empty"
        colour = "tab:green" if list(c) == [i] else ("0.5" if not c else "tab:red")
        rows.append((FINGER_NAMES[i], what, colour))
    return rows


def contact_sheet(frames: list[tuple[str, Any]], path: Path, initial: dict[str, Any] | None = None,
                  final_contains: list[list[int]] | None = None) -> Path:
    """One frame per primitive, labelled, in a grid (PNG), with the glove's topology beside them.

    Args:
        frames: (label, RGB image) per primitive.
        path: PNG to write.
        initial: the trial's initial condition (``metrics["initial"]``: ``contains``, ``fold_deg``).
        final_contains: ``metrics["final_contains"]`` (which hand fingers each glove finger holds at the end).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dressbot.garments.glove import FINGER_NAMES

    n = max(1, len(frames))
    cols = min(2, n)
    rows = (n + cols - 1) // cols
    topo = initial is not None
    aspect = max((np.asarray(img).shape[1] / np.asarray(img).shape[0] for _, img in frames), default=4 / 3)
    w_frame = 2.6 * aspect
    fig = plt.figure(figsize=(w_frame * cols + (3.4 if topo else 0), 2.8 * rows))
    gs = fig.add_gridspec(rows, cols + (1 if topo else 0),
                          width_ratios=[w_frame] * cols + ([3.4] if topo else []))
    for k, (label, img) in enumerate(frames):
        ax = fig.add_subplot(gs[k // cols, k % cols])
        ax.imshow(np.asarray(img))
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    if topo and initial is not None:
        ax = fig.add_subplot(gs[:, cols])
        ax.axis("off")
        y = 0.97
        ax.text(0.0, y, "glove topology\n(glove finger: hand finger(s) in it)", fontsize=9, weight="bold",
                va="top", transform=ax.transAxes)
        y -= 0.12
        blocks = [("initial", initial.get("contains", []))]
        if final_contains is not None:
            blocks.append(("final", final_contains))
        for title, contains in blocks:
            ax.text(0.0, y, title + (f" (fold {initial.get('fold_deg', float('nan')):.1f} deg)"
                                     if title == "initial" else ""), fontsize=8.5, weight="bold",
                    va="top", transform=ax.transAxes)
            y -= 0.065
            for glove_finger, what, colour in _topology_rows(contains):
                ax.text(0.04, y, f"{glove_finger:<7}: {what}", fontsize=8, family="monospace", color=colour,
                        va="top", transform=ax.transAxes)
                y -= 0.055
            inside = {j for c in contains for j in c}
            loose = [f for j, f in enumerate(FINGER_NAMES) if j not in inside]
            if loose:
                ax.text(0.04, y, "in the glove palm, no glove finger:\n  " + ", ".join(loose), fontsize=7.5,
                        color="tab:red", va="top", transform=ax.transAxes)
                y -= 0.09
            y -= 0.04
        ax.text(0.0, y, "green: own finger; red: misplaced\nor two fingers; grey: empty", fontsize=7,
                va="top", transform=ax.transAxes, color="0.3")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return palette_png(path)


def force_plot(log: Any, path: Path, trace: Any = None) -> Path:
    """Force magnitude at each glove grasp over the trial: true (simulator) and, with ``trace`` (a
    :class:`~dressbot.experiments.filmstrip.ForceTrace` of the trial's world), the joint-torque wrench
    estimate the controllers and the caught test read; the 5 N caught and 15 N safety lines, and the
    primitives as shaded spans."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grasps = ("left", "right")
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 4.6), sharex=True)
    baxter = {g: a for a, g in GRASP_OF_BAXTER_ARM.items()}
    have_trace = trace is not None and bool(trace.t_s)
    spans = [(t0, d.split(":")[0]) for t0, n, d in log.events if n == "select"]
    end_s = log.t_s[-1] if log.t_s else 0.0
    shade = {"pulling": "0.92", "angle_alignment": "#fde4bd", "base_to_tip": "#d5ecd1"}
    for ax, grasp in zip(axes, grasps, strict=True):
        for k, (t0, name) in enumerate(spans):
            t1 = spans[k + 1][0] if k + 1 < len(spans) else end_s
            ax.axvspan(t0, t1, color=shade.get(name.split(" ")[0], "0.95"), lw=0, zorder=0)
            if grasp == "left":
                ax.text(t0 + 0.2, 14.5, name.replace("angle_alignment", "angle align.").replace(" on ", "\n"),
                        fontsize=6, va="top")
        if have_trace:
            true_n, est_n = trace.magnitudes(baxter[grasp])
            ax.plot(trace.t_s, est_n, color="tab:orange", lw=0.7, alpha=0.9,
                    label="estimate |F̂| (joint torques; what the controllers read)")
            ax.plot(trace.t_s, true_n, color="k", lw=1.2, label="true |F| (simulator)")
        else:
            ax.plot(log.t_s, log.force_left_n if grasp == "left" else log.force_right_n, color="k", lw=1.2,
                    label="true |F| (simulator; no estimate recorded on this backend)")
        ax.axhline(5.0, color="tab:blue", ls="--", lw=0.9, label="caught: 5 N on the estimate")
        ax.axhline(15.0, color="r", ls=":", lw=0.9, label="safety stop: 15 N")
        ax.set_ylim(0.0, 16.0)
        ax.set_ylabel(f"{grasp} grasp\n(Baxter {baxter[grasp]}) [N]", fontsize=8)
    axes[0].legend(fontsize=6.5, loc="center right", framealpha=0.9)
    axes[-1].set_xlabel("simulated time [s]")
    axes[-1].set_xlim(0.0, max(end_s, 1e-3))
    axes[0].set_title("force magnitude at each glove grasp; shaded: pulling (grey), angle alignment (orange), "
                      "base-to-tip (green)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def scene_figures(records: list[dict[str, Any]], out_dir: Path) -> list[tuple[Path, str]]:
    """Filmstrips of one successful and one failed Table I trial of ours (re-run with the scene recorded)."""
    from dressbot.experiments.filmstrip import label_from_events, pick_success_failure, trial_filmstrip
    from dressbot.experiments.runner import TrialSpec
    from dressbot.tasks.glove.trial import trial_fn

    ok, bad = pick_success_failure(records, lambda r: r["experiment"] == "glove.table1" and r["method"] == "ours")
    out: list[tuple[Path, str]] = []
    for kind, r in (("success", ok), ("failure", bad)):
        if r is None:
            continue
        spec = TrialSpec(r["experiment"], r["method"], int(r["seed"]), dict(r["params"]))

        def run(rec: SceneRecorder, spec: TrialSpec = spec) -> tuple[str, str]:
            res = trial_fn(spec)
            rec.relabel(label_from_events(res.events, primitive_label))
            ending = "success" if res.success else f"failure ({res.metrics.get('terminated', '')})"
            return ending, f"Table I, ours, seed {spec.seed}: scene (external view, torso camera)"

        fig = trial_filmstrip(run, FILMSTRIP, out_dir / f"scene_{kind}.png", f"glove, ours, seed {spec.seed}")
        if fig is not None:
            out.append(fig)
    return out


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the glove experiments at ``profile`` and return the report section."""
    from dataclasses import asdict, replace

    from dressbot.tasks.glove.experiments import PROFILES, comparison_rows, run_bench

    # the report's glove section runs the development seeds only (its cost in ``dressbot reproduce`` is
    # unchanged); ``dressbot glove bench`` reports the held-out seeds beside them
    plan = replace(PROFILES[profile], held_out_seed=None)
    summary, records, figs = run_bench(plan, Path(out_dir), progress=progress)
    scenes = scene_figures(records, Path(out_dir))
    figs = [*figs, *scenes]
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

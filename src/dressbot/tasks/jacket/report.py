"""``dressbot reproduce`` section of seed 003 (personalised jacket dressing)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from dressbot.experiments.filmstrip import ExternalView, FilmstripConfig
from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection

#: the scene pictures of ``dressbot jacket run``: Baxter, the seated user and both armholes, from the
#: user's front right; the head-mounted top-view camera beside it
FILMSTRIP = FilmstripConfig(ExternalView(lookat=(0.7, 0.0, 0.95), distance_m=1.8, azimuth_deg=210.0,
                                         elevation_deg=-35.0), interval_s=0.5)
#: the right arm chain's segments, hand first (``garments.jacket.ArmholeState.segment``)
ARM_SEGMENTS = ("hand", "forearm", "upper arm")


def garment_label(world: Any) -> str:
    """The jacket's topology in a world (simulator truth, for picture labels): where the right armhole
    is and whether the left arm is in."""
    from dressbot.garments.jacket import JacketGarment

    for g in world.garments:
        if isinstance(g, JacketGarment):
            r = g.right
            right = "done (at the shoulder)" if r.done else (
                f"around the {ARM_SEGMENTS[r.segment]}" if 0 <= r.segment < len(ARM_SEGMENTS) else "off the arm")
            return f"right armhole {right}; left arm {'in' if g.left_on else 'out'}"
    return ""


def force_plot(trace: Any, path: Path, limit_n: float, events: list[tuple[float, str, str]], title: str = "") -> Path:
    """Force magnitude at each gripper over a trial: the true force (simulator) and the joint-torque
    estimate the safety monitor stops on, with its limit and the trial's events.

    Args:
        trace: the trial's :class:`~dressbot.experiments.filmstrip.ForceTrace`.
        path: PNG to write.
        limit_n: the safety monitor's force limit [N] (``TrialConfig.force_limit_n``).
        events: the trial's events (time [s], name, detail).
        title: figure title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(8, 3.2))
    colours = {"left": ("tab:blue", "navy"), "right": ("tab:orange", "saddlebrown")}
    for arm in sorted(trace.true_n):
        true_n, est_n = trace.magnitudes(arm)
        light, dark = colours.get(arm, ("0.6", "k"))
        ax.plot(trace.t_s, est_n, color=light, lw=0.7, alpha=0.7,
                label=f"{arm} gripper: estimate (safety monitor input)")
        ax.plot(trace.t_s, true_n, color=dark, lw=1.3, zorder=3, label=f"{arm} gripper: true (simulator)")
    ax.axhline(limit_n, color="r", ls="--", lw=0.9, label=f"safety stop ({limit_n:g} N on the estimate)")
    top = max(limit_n * 1.1, float(np.nanmax([m.max() if len(m) else 0.0 for a in trace.true_n
                                               for m in trace.magnitudes(a)] or [0.0])) * 1.05)
    for t, name, _ in events:
        ax.axvline(t, color="0.6", lw=0.6)
        ax.text(t, top * 0.98, name.replace("_", " "), rotation=90, fontsize=6, va="top")
    ax.set_ylim(0.0, top)
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("force magnitude at the gripper [N]")
    ax.legend(fontsize=6.5, loc="center left", framealpha=0.9)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def ending(res: Any) -> str:
    """How a jacket trial (``TrialResult``) ended, in words: success, or what failed."""
    if res.success:
        return "success"
    failure = res.metrics.get("failure") or (
        "left arm not in its armhole" if not res.metrics.get("left_done", True)
        else "right armhole not pulled to the shoulder")
    return f"failure: {failure}"


def scene_figures(stream: Path, out_dir: Path) -> list[tuple[Path, str]]:
    """Filmstrips of one successful and one failed end-to-end trial of the personalised mode (development
    seeds), re-run from the bench's trial stream with the scene recorded."""
    from dressbot.experiments.filmstrip import pick_success_failure, trial_filmstrip
    from dressbot.experiments.runner import TrialSpec, load_records
    from dressbot.tasks.jacket.bench import jacket_trial

    records = load_records(stream)
    ok, bad = pick_success_failure(records, lambda r: r["method"] == "personalised"
                                   and not r["params"].get("held_out", False) and r["params"].get("robot") == "sim")
    out: list[tuple[Path, str]] = []
    for kind, r in (("success", ok), ("failure", bad)):
        if r is None:
            continue
        spec = TrialSpec(r["experiment"], r["method"], int(r["seed"]), dict(r["params"]))

        def run(rec: Any, spec: TrialSpec = spec) -> tuple[str, str]:
            res = jacket_trial(spec)
            return (ending(res), f"personalised, limitation {spec.params['limitation']:g}, seed {spec.seed}: scene")

        fig = trial_filmstrip(run, FILMSTRIP, out_dir / f"scene_{kind}.png",
                              f"jacket, personalised, seed {spec.seed}", label=lambda rec: garment_label(rec.world))
        if fig is not None:
            out.append(fig)
    return out


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the jacket bench of ``profile`` into ``out_dir`` and return the report section."""
    from dressbot.tasks.jacket.bench import TRIALS, run_bench
    from dressbot.tasks.jacket.table2 import PROFILES

    summary = run_bench(profile, Path(out_dir), progress=progress)
    scenes = scene_figures(Path(out_dir) / f"trials_{profile}.jsonl", Path(out_dir))
    rows = []
    for r in summary["table2"]:
        paper = f"{100 * r['paper_accuracy']:.2f} %" if r["paper_accuracy"] is not None else "-"
        note = ("synthetic capsule body with clean colour labels: easier than real clothing"
                if r["paper_accuracy"] is not None and r["accuracy"] > r["paper_accuracy"] else "")
        rows.append(ComparisonRow(f"Table II, {r['images']} images, depth {r['depth']}: accuracy", paper,
                                  f"{100 * r['accuracy']:.2f} %", r["accuracy"], note))
    from dressbot.experiments.over_studies import fmt

    for key, label in (("jacket", ""), ("jacket_held_out", ", held-out studies")):
        j = summary.get(key)
        if j is None:
            continue
        over = j["over_studies"]["by_mode"]
        for mode, g in j["by_mode"].items():
            d = over.get(mode, {})
            rows.append(ComparisonRow(f"jacket trials, {mode}: success{label}", "2/2 users (qualitative)",
                                      f"{g['successes']}/{g['trials']}; per study {fmt(d.get('success_rate', {}))}",
                                      g["success_rate"], f"failures: {g['failures']}"))
            e = d.get("effort", {})
            if e.get("median") is not None:
                rows.append(ComparisonRow(f"jacket trials, {mode}: user's effort of the step-2 reach{label}", "-",
                                          f"{fmt(e)}; range margin {fmt(d['reach_range_margin_deg'], digits=1)} deg",
                                          e["median"], "median [95 % interval] over studies"))
    t2 = PROFILES[profile]
    tp = TRIALS[profile]
    return ReportSection(
        key="jacket",
        title="Seed 003: user modelling and personalised jacket dressing (Gao, Chang, Demiris, IROS 2015)",
        summary={"table2": summary["table2"], "jacket": summary["jacket"],
                 "jacket_held_out": summary.get("jacket_held_out")},
        rows=rows,
        figures=[*scenes,
                 (Path(out_dir) / "fig4_movement_spaces.png", "Fig. 4: per-joint GMM movement spaces, Motions A-D")],
        parameters={"train_sizes": t2.train_sizes, "depths": t2.depths,
                    "test_frames_per_motion": t2.test_frames_per_motion, "features_per_node": t2.forest.n_features,
                    "thresholds_per_feature": t2.forest.n_thresholds, "limitations": tp.limitations,
                    "modes": tp.modes, "seeds_per_cell": tp.seeds, "held_out_studies": tp.held_out,
                    "studies": summary["studies"], "user_frames_motions_A_D": tp.user_frames,
                    "robot": summary.get("robot", "sim")},
        discussion=[
            "Per-pixel accuracy is higher than the paper's because the simulated user is a capsule body whose "
            "eight colours are labelled almost perfectly; real clothing, hair and sensor artefacts are absent.",
            "Jacket trials fail through mechanisms: an armhole goal out of the limited arm's reach, an arm that "
            "moved after step 2 (the paper assumes it does not), a caught armhole (the safety monitor stops at 15 N "
            "of estimated end-effector force), or a left armhole the user cannot pull into.",
        ],
    )

"""``dressbot reproduce`` section of seed 003 (personalised jacket dressing)."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the jacket bench of ``profile`` into ``out_dir`` and return the report section."""
    from dressbot.tasks.jacket.bench import TRIALS, run_bench
    from dressbot.tasks.jacket.table2 import PROFILES

    summary = run_bench(profile, Path(out_dir), progress=progress)
    rows = []
    for r in summary["table2"]:
        paper = f"{100 * r['paper_accuracy']:.2f} %" if r["paper_accuracy"] is not None else "-"
        note = ("synthetic capsule body with clean colour labels: easier than real clothing"
                if r["paper_accuracy"] is not None and r["accuracy"] > r["paper_accuracy"] else "")
        rows.append(ComparisonRow(f"Table II, {r['images']} images, depth {r['depth']}: accuracy", paper,
                                  f"{100 * r['accuracy']:.2f} %", r["accuracy"], note))
    from dressbot.tasks.jacket.studies import fmt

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
        figures=[(Path(out_dir) / "fig4_movement_spaces.png", "Fig. 4: per-joint GMM movement spaces, Motions A-D")],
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

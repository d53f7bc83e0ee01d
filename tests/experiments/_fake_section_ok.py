"""A stand-in system report module (``build_section``) for testing the report machinery."""

from __future__ import annotations

from pathlib import Path

from dressbot.experiments.report_types import ComparisonRow, ReportSection
from dressbot.experiments.runner import TrialSpec, demo_trial, run_trials, success_summary

N_TRIALS = {"tiny": 12, "quick": 40, "full": 200}


def build_section(profile: str, out_dir: Path, progress: bool) -> ReportSection:
    specs = [TrialSpec("fake.table", m, s, {"p_success": p}) for m, p in (("ours", 0.8), ("baseline", 0.3))
             for s in range(N_TRIALS[profile])]
    recs = run_trials(demo_trial, specs, stream_path=out_dir / "trials.jsonl", n_workers=1, progress=progress)
    by_method = {m: success_summary([r for r in recs if r["method"] == m]) for m in ("ours", "baseline")}
    mean_time = sum(r["time_s"] for r in recs if r["method"] == "ours") / N_TRIALS[profile]
    summary = {"methods": by_method, "mean_time_s": mean_time, "n_per_method": N_TRIALS[profile]}

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.bar(list(by_method), [v["success_rate"] for v in by_method.values()])
    fig.savefig(out_dir / "rates.png", dpi=50)
    plt.close(fig)

    rows = [
        ComparisonRow(f"Table X, {m}: success rate", "23/30 <b>", f"{v['successes']}/{v['trials']}",
                      ours_value=v["success_rate"], note=f"{m} & co")
        for m, v in by_method.items()
    ]
    rows.append(ComparisonRow("mean time [s]", "12.0", f"{mean_time:.1f}", ours_value=mean_time))
    rows.append(ComparisonRow("qualitative", "works", "works"))
    return ReportSection(
        key="glove", title="Fake system (test stand-in)", summary=summary, rows=rows,
        figures=[(out_dir / "rates.png", "success rates")],
        parameters={"seeds": "0..n-1", "p_success": {"ours": 0.8, "baseline": 0.3}},
        discussion=["Ours is better than the baseline by construction of the stand-in."],
    )

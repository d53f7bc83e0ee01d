"""The shoe section of ``dressbot reproduce``: the simulated user study of seed 002 beside the paper."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from dressbot.experiments.filmstrip import ExternalView, FilmstripConfig
from dressbot.experiments.report_types import ComparisonRow, Profile, ReportSection

#: the scene pictures of ``dressbot shoe assist``: the seated user, the WAM and the shoe platform, from
#: behind the user's left; the Kinect 1 (shoes) and Kinect 2 (user) images beside it
FILMSTRIP = FilmstripConfig(ExternalView(lookat=(0.65, -0.15, 0.45), distance_m=2.0, azimuth_deg=215.0,
                                         elevation_deg=-25.0), interval_s=0.5, height_px=200,
                            external_width_px=300)


def _pct(x: float | None) -> str:
    return f"{100 * x:.1f} %" if isinstance(x, float) and math.isfinite(x) else "n/a"


def _anova(s: dict[str, Any], dv: str, factor: str) -> dict[str, Any]:
    a = s.get("anova", {}).get(dv, {})
    res = a.get(factor) if isinstance(a, dict) else None
    return res if isinstance(res, dict) and res.get("F") is not None else {}


def _fmt(x: Any) -> str:
    return f"{x:.2f}" if isinstance(x, int | float) and math.isfinite(x) else "n/a"


def _num(x: Any) -> float | None:
    return float(x) if isinstance(x, int | float) and math.isfinite(x) else None


def comparison_rows(s: dict[str, Any]) -> list[ComparisonRow]:
    """Rows of the paper-vs-ours table; every ``ours_value`` is a number of ``s`` (None when undefined)."""
    rows = [
        ComparisonRow("task success, all trials (§V)", "97.5 %", _pct(s["success_rate"]), _num(s["success_rate"]),
                      "failures: shoes dropped when the foot met the shoe off its opening (foot-shoe geometry), "
                      "utterances never recognised"),
        ComparisonRow("corrections reduced by personalisation, group 2 vs 1 (Fig. 9)", "79.2 %",
                      _pct(s["corrections_reduction"]), _num(s["corrections_reduction"]),
                      "corrections come from wrong shoes picked after pointing or misrecognised colours"),
        ComparisonRow("pointing-trial time reduced by personalisation (Fig. 10)", "23.3 %",
                      _pct(s["pointing_time_reduction"]), _num(s["pointing_time_reduction"]), ""),
        ComparisonRow("group 1: pointing slower than speech (Fig. 10)", "24.2 %",
                      _pct(s["group1_pointing_slower"]), _num(s["group1_pointing_slower"]),
                      "times over completed trials only"),
        ComparisonRow("extension, not in the paper: corrections reduced, elevation calibration (2e) vs 1", "—",
                      _pct(s.get("corrections_reduction_elevation")), _num(s.get("corrections_reduction_elevation")),
                      "group 2's participants, Algorithm 1 plus an elevation line, same samples and trial seeds"),
        ComparisonRow("false accepts per trial (near-miss / out-of-grammar phrases accepted)", "—",
                      _fmt(s.get("false_accepts_per_trial")), _num(s.get("false_accepts_per_trial")),
                      "participants say near misses 10 %, remarks 5 %, repeats 5 % of commands (our choice)"),
    ]
    for dv, factor, paper in (("corrections", "modality", "F(1, 10) = 5.022, p = 0.049"),
                              ("corrections", "group", "F(1, 10) = 10.011, p = 0.01"),
                              ("time_s", "group", "F(1, 10) = 4.945, p = 0.05")):
        a = _anova(s, dv, factor)
        if a:
            ours = f"F({a['df1']}, {a['df2']}) = {a['F']:.3f}, p = {a['p']:.3f}"
            rows.append(ComparisonRow(f"mixed ANOVA {dv}: {factor} effect", paper, ours, a["p"], "p value"))
        else:
            rows.append(ComparisonRow(f"mixed ANOVA {dv}: {factor} effect", paper, "n/a", None,
                                      "not computed (too few participants or no variance)"))
    return rows


def scene_figures(out_dir: Path) -> list[tuple[Path, str]]:
    """Filmstrips of one successful and one failed study trial (group 1: re-running it writes no profile),
    re-run from the study's trial stream with the scene recorded."""
    from dressbot.experiments.filmstrip import pick_success_failure, trial_filmstrip
    from dressbot.experiments.runner import TrialSpec, load_records
    from dressbot.tasks.shoe.study import trial_fn

    records = load_records(out_dir / "trials.jsonl")
    ok, bad = pick_success_failure(records, lambda r: r.get("metrics", {}).get("group") == 1
                                   and r.get("metrics", {}).get("robot") in ("sim", "mujoco"))
    out: list[tuple[Path, str]] = []
    for kind, r in (("success", ok), ("failure", bad)):
        if r is None:
            continue
        spec = TrialSpec(r["experiment"], r["method"], int(r["seed"]), dict(r["params"]))

        def run(rec: Any, spec: TrialSpec = spec) -> tuple[str, str]:
            res = trial_fn(spec)
            m = res.metrics
            how = f"delivered {m['delivered']}/2, dropped {m['dropped']}, not held {m['not_held']}"
            return (("success: " if res.success else "failure: ") + how,
                    f"study trial, {spec.method}, participant {m['participant']} (group 1): scene")

        fig = trial_filmstrip(run, FILMSTRIP, out_dir / f"scene_{kind}.png", f"shoe study, {spec.method}")
        if fig is not None:
            out.append(fig)
    return out


def build_section(profile: Profile, out_dir: Path, progress: bool) -> ReportSection:
    """Run the study at ``profile`` (tiny: 2 participants x 1 trial; quick/full: 12 x 5) and report it."""
    from dataclasses import asdict

    from dressbot.tasks.shoe.study import PROFILES, run_study

    out = Path(out_dir)
    summary = run_study(out, profile=profile, progress=progress)
    figs = [(out / "fig9_corrections.png", "Corrections per trial by modality and group (cf. Fig. 9)"),
            (out / "fig10_time.png", "Task completion time by modality and group (cf. Fig. 10)")]
    figs = [*scene_figures(out), *((p, c) for p, c in figs if p.exists())]
    g = summary["groups"]
    discussion = [
        "Simulated participants (stated trait distributions, docs/shoe.md) with the "
        + ("simulated WAM in MuJoCo (IK per directional point, joint-space moves, welded grasp; the robot's "
           "simulated motion advances the trial clock)" if summary.get("robot") in ("sim", "mujoco")
           else "kinematic WAM (the same joint-space moves without arm dynamics)")
        + "; every command "
        "is espeak-ng speech in the participant's voice, with room noise, through the real pocketsphinx "
        "recogniser with out-of-grammar rejection; pointing goes through the simulated Kinect 2 skeleton, "
        "eqs. (1)-(3) and the participant's calibration. People point as people do: the fingertip on the "
        "line from an aiming origin between shoulder and dominant eye to the shoe, the robot reading the "
        "elbow-wrist ray; the shoe hangs on its ribbon and is on when the foot capsule ends inside it.",
        f"Corrections per trial: group 1 {_fmt(g['1']['speech']['corrections'])} (speech) / "
        f"{_fmt(g['1']['pointing']['corrections'])} (pointing), group 2 {_fmt(g['2']['speech']['corrections'])} / "
        f"{_fmt(g['2']['pointing']['corrections'])}.",
        "NASA-TLX workload is not simulated (no numbers are fabricated); dressbot shoe tlx scores real "
        "questionnaires.",
    ]
    params = {"profile": profile, **asdict(PROFILES[profile]), "seed": summary.get("seed")}
    short = {k: v for k, v in summary.items() if k not in ("participants",)}
    return ReportSection(key="shoe", title="Personalised shoe-fitting assistant (seed 002)", summary=short,
                         rows=comparison_rows(summary), figures=figs, parameters=params, discussion=discussion)

"""The three experiments of seed 000 §IV (Table I, Fig. 4, Fig. 5): trial specs, summaries, outputs.

Every experiment runs on the development seeds (from ``BenchPlan.seed``) and, side by side, on a held-out
range (from ``BenchPlan.held_out_seed``, :data:`HELD_OUT_SEED` by default in the quick and full profiles)
that no design or parameter decision looked at (issue 12). Held-out trials are the same specs under
experiment names with ``.heldout`` (``glove.heldout.table1``); :func:`summarise` reports both.
``benchmarks/glove_table1.py`` builds its trials and tables with the same functions.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dressbot.core.errors import InputError
from dressbot.core.io import write_atomic, write_json
from dressbot.experiments.runner import TrialSpec, run_trials, success_summary, write_table
from dressbot.tasks.glove.trial import METHODS, trial_fn

PAPER = {
    "table1": {"baseline_1": (2, 30), "baseline_2": (9, 30), "ours": (23, 30)},
    "fig5": {"hybrid": (35, 40), "vision_only": (26, 40)},
}


@dataclass(frozen=True)
class BenchPlan:
    """Trial counts of one bench run (paper: 30 per method, 10 per misplacement count, 40 per controller)."""

    table1_trials: int = 30
    fig4_trials: int = 10
    fig5_trials: int = 40
    seed: int = 0
    #: robot backend per experiment: "sim" (MuJoCo Baxter) or "kinematic" (docs/glove.md)
    table1_robot: str = "sim"
    fig4_robot: str = "sim"
    fig5_robot: str = "sim"
    #: the world's glove of every trial: "reduced" (reduced-order) or "flex" (cloth; docs/cloth.md)
    garment: str = "reduced"
    #: first held-out seed (the same trial counts as on the development seeds), None: no held-out trials
    held_out_seed: int | None = None
    #: Fig. 4's numbers of misplaced glove fingers (seed 000: 1 to 4)
    fig4_counts: tuple[int, ...] = (1, 2, 3, 4)
    #: primitive budget of each Fig. 4 trial; None: the task's own (``GloveTaskConfig.max_primitives``)
    fig4_max_primitives: int | None = None


#: the first held-out seed: no design or parameter decision of the glove looked at seeds 1000 and above
HELD_OUT_SEED = 1000

PROFILES = {
    # tiny (tests): one trial each; Fig. 4's misplaced-finger trials simulate 3-5 min each (base-to-tip
    # runs to its budget while the opening is not seen over the tip), so the smoke profile runs them on
    # the kinematic arm, only for the ends of the range, 1 and 4 misplaced fingers, and with a budget of
    # 6 primitives instead of 20 (the rows name each experiment's backend, the plot its counts, the
    # records their budget)
    "tiny": BenchPlan(1, 1, 1, fig4_robot="kinematic", fig4_counts=(1, 4), fig4_max_primitives=6),
    "quick": BenchPlan(10, 3, 10, held_out_seed=HELD_OUT_SEED),
    "full": BenchPlan(30, 10, 40, held_out_seed=HELD_OUT_SEED),
}

_EXPERIMENTS = ("table1", "fig4", "fig5")


def experiment_name(kind: str, held_out: bool = False) -> str:
    """The trial records' experiment name: ``glove.table1`` or, on the held-out seeds, ``glove.heldout.table1``."""
    return f"glove.heldout.{kind}" if held_out else f"glove.{kind}"


def seed_range(text: str) -> list[int]:
    """Seeds of a range written ``"1000-1029"`` (inclusive) or one seed ``"7"``."""
    a, _, b = text.strip().partition("-")
    try:
        lo, hi = int(a), int(b or a)
    except ValueError:
        raise InputError(f"seed range {text!r}: expected 'first-last' or one seed, e.g. '1000-1029'") from None
    if lo < 0 or hi < lo:
        raise InputError(f"seed range {text!r}: need 0 <= first <= last")
    return list(range(lo, hi + 1))


def held_out_seed(text: str) -> int:
    """The first held-out seed from ``--held-out`` (one seed; the counts are the development ones)."""
    seeds = seed_range(text)
    if len(seeds) != 1:
        raise InputError(f"--held-out {text!r}: give the first held-out seed (e.g. 1000); the trial counts "
                         "are the development ones")
    return seeds[0]


def table1_specs(seeds: list[int], robot: str, methods: tuple[str, ...] | list[str] = METHODS,
                 held_out: bool = False, params: dict[str, Any] | None = None) -> list[TrialSpec]:
    """Table I trials: every method on every seed (``params`` adds to the scenario's, e.g. ``glove``)."""
    p = {"scenario": "table1", "robot": robot, **(params or {})}
    name = experiment_name("table1", held_out)
    return [TrialSpec(name, m, s, dict(p)) for s in seeds for m in methods]


def specs(plan: BenchPlan) -> list[TrialSpec]:
    out = _specs(plan)
    if plan.garment == "reduced":
        return out
    return [TrialSpec(s.experiment, s.method, s.seed,
                      {**s.params, "config": {**s.params.get("config", {}), "garment": plan.garment}}) for s in out]


def _specs(plan: BenchPlan) -> list[TrialSpec]:
    out = _seed_set(plan, plan.seed, held_out=False)
    if plan.held_out_seed is None:
        return out
    n = max(plan.table1_trials, plan.fig4_trials, plan.fig5_trials)
    if plan.held_out_seed < plan.seed + n and plan.seed < plan.held_out_seed + n:
        raise InputError(f"held-out seeds {plan.held_out_seed}-{plan.held_out_seed + n - 1} overlap the "
                         f"development seeds {plan.seed}-{plan.seed + n - 1}")
    return out + _seed_set(plan, plan.held_out_seed, held_out=True)


def _seed_set(plan: BenchPlan, first: int, held_out: bool) -> list[TrialSpec]:
    out = table1_specs([first + k for k in range(plan.table1_trials)], plan.table1_robot, held_out=held_out)
    budget = {} if plan.fig4_max_primitives is None else {"config": {"max_primitives": plan.fig4_max_primitives}}
    for n in plan.fig4_counts:
        for k in range(plan.fig4_trials):
            out.append(TrialSpec(experiment_name("fig4", held_out), "ours", first + k,
                                 {"scenario": "misplaced", "n": n, "robot": plan.fig4_robot, **budget}))
    for k in range(plan.fig5_trials):
        for m in ("hybrid", "vision_only"):
            out.append(TrialSpec(experiment_name("fig5", held_out), m, first + k,
                                 {"scenario": "fig5", "robot": plan.fig5_robot}))
    return out


def _robots(records: list[dict[str, Any]]) -> str:
    """The robot backend(s) of these trials ("sim", "kinematic" or both, comma-separated)."""
    return ",".join(sorted({str(r["params"].get("robot", "kinematic")) for r in records})) or "-"


def _clean_base_to_tip(record: dict[str, Any]) -> bool:
    b2t = [s for s in record["metrics"].get("sequence", []) if s.get("primitive") == "base_to_tip"]
    # the true outcome (the world's fingertip entry), not the perceived one; older records have only "ok"
    return all(s.get("true_ok", s.get("ok")) and s.get("needed", True) for s in b2t)


def _seeds_text(records: list[dict[str, Any]]) -> str:
    seeds = sorted({int(r["seed"]) for r in records})
    return f"{seeds[0]}-{seeds[-1]}" if seeds else "-"


def _median(values: list[float]) -> float:
    v = sorted(values)
    h = len(v) // 2
    return v[h] if len(v) % 2 else 0.5 * (v[h - 1] + v[h])


def robot_hand_contact(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The trials' peak robot-hand contact forces (MuJoCo contacts; issue 12): max and median [N], and how
    many trials exceeded the caught threshold (5 N) and the safety stop (15 N); None without trials."""
    peaks = [float(r["metrics"].get("peak_robot_hand_contact_n", 0.0)) for r in records]
    if not peaks:
        return None
    return {"max_n": max(peaks), "median_n": _median(peaks), "over_5n": sum(p > 5.0 for p in peaks),
            "over_15n": sum(p > 15.0 for p in peaks)}


def _summed(records: list[dict[str, Any]], key: str) -> dict[str, int]:
    tot: Counter[str] = Counter()
    for r in records:
        tot.update(r["metrics"].get(key, {}))
    return {k: v for k, v in tot.items() if v}


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The ``--json`` summary: table1, fig4, fig5 of the development seeds, and the same under
    ``held_out`` when the records include held-out trials."""
    out = _summarise_set(records, held_out=False)
    if any(r["experiment"].startswith("glove.heldout.") for r in records):
        out["held_out"] = _summarise_set(records, held_out=True)
    return out


def _summarise_set(records: list[dict[str, Any]], held_out: bool) -> dict[str, Any]:
    names = {k: experiment_name(k, held_out) for k in _EXPERIMENTS}
    t1 = {}
    table1 = [r for r in records if r["experiment"] == names["table1"]]
    for m in METHODS:
        rs = [r for r in table1 if r["method"] == m]
        t1[m] = success_summary(rs)
        fails = Counter(str(r["metrics"].get("terminated", "")) for r in rs if not r["success"])
        t1[m]["failure_terminations"] = dict(fails.most_common())
        t1[m]["robot"] = _robots(rs)
        t1[m]["seeds"] = _seeds_text(rs)
        t1[m]["robot_hand_contact"] = robot_hand_contact(rs)
    fig4: dict[str, Any] = {}
    for n in (1, 2, 3, 4):
        rs = [r for r in records if r["experiment"] == names["fig4"] and r["params"].get("n") == n]
        if not rs:
            continue
        # seed 000 §IV-C: "failure cases from incorrect misalignment detection or controller failure were
        # not taken into consideration": a valid trial succeeded, every base-to-tip in it succeeded, and
        # each was selected for a glove finger that truly was not on its finger
        valid = [r for r in rs if r["success"] and _clean_base_to_tip(r)]
        counts = [int(r["metrics"]["counts"]["base_to_tip"]) for r in valid]
        fig4[str(n)] = {
            "trials": len(rs),
            "seeds": _seeds_text(rs),
            "valid_trials": len(valid),
            "base_to_tip_counts": counts,
            "mean": (sum(counts) / len(counts)) if counts else None,
            "max": max(counts) if counts else None,
            "exceeds_misplaced": sum(1 for c in counts if c > n),
            "exceeds_not_around": sum(1 for r, c in zip(valid, counts, strict=True)
                                      if c > int(r["metrics"]["initial"].get("not_around", n))),
        }
    fig5 = {}
    for m in ("hybrid", "vision_only"):
        rs = [r for r in records if r["experiment"] == names["fig5"] and r["method"] == m]
        fig5[m] = success_summary(rs)
        fig5[m]["mean_peak_force_n"] = (sum(max(r["peak_force_n"].values()) for r in rs) / len(rs)) if rs else None
        fig5[m]["robot"] = _robots(rs)
        fig5[m]["seeds"] = _seeds_text(rs)
    return {"table1": t1, "fig4": fig4, "fig5": fig5,
            "perception_fallbacks": _summed(table1, "perception_fallbacks"),
            "oracle_reads": _summed(table1, "oracle_reads")}


def table1_cell(summary: dict[str, Any], method: str) -> str:
    """``"4/15 (11 at 10 backtracks, ...)"``: a method's Table I successes and how its failures ended."""
    s = summary["table1"][method]
    fails = ", ".join(f"{v} {k}" for k, v in s.get("failure_terminations", {}).items())
    return f"{s['successes']}/{s['trials']}" + (f" ({fails})" if fails else "")


def contact_cell(summary: dict[str, Any], method: str) -> str:
    """``"9.1 / 7.3, 9 / 0"``: peak robot-hand contact max / median [N], trials > 5 N / > 15 N."""
    c = summary["table1"][method].get("robot_hand_contact")
    if not c:
        return "-"
    return f"{c['max_n']:.1f} / {c['median_n']:.1f}, {c['over_5n']} / {c['over_15n']}"


def table1_markdown(summary: dict[str, Any]) -> str:
    """Table I beside the paper, development and held-out seeds side by side, with the robot-hand contact
    and the perception fallbacks and oracle reads (the tables of docs/glove.md)."""
    held = summary.get("held_out")
    sets = [("dev", summary)] + ([("held-out", held)] if held else [])
    seeds = {name: s["table1"][METHODS[0]]["seeds"] for name, s in sets}
    lines = ["| Table I | paper | " + " | ".join(f"{n} seeds {seeds[n]}" for n, _ in sets) + " |",
             "|---|---|" + "---|" * len(sets)]
    for m in METHODS:
        k, n = PAPER["table1"][m]
        lines.append(f"| {m} | {k}/{n} | " + " | ".join(table1_cell(s, m) for _, s in sets) + " |")
    lines += ["", "| robot-hand contact: peak max / median [N], trials > 5 N / > 15 N | "
              + " | ".join(n for n, _ in sets) + " |", "|---|" + "---|" * len(sets)]
    for m in METHODS:
        lines.append(f"| {m} | " + " | ".join(contact_cell(s, m) for _, s in sets) + " |")
    lines.append("")
    for name, s in sets:
        fb = ", ".join(f"{k} {v}" for k, v in s["perception_fallbacks"].items()) or "0"
        orc = ", ".join(f"{k} {v}" for k, v in s["oracle_reads"].items()) or "0"
        lines.append(f"Table I, {name}: perception fallbacks: {fb}; oracle reads: {orc}")
    return "\n".join(lines) + "\n"


def _fmt(k: int, n: int) -> str:
    return f"{k}/{n}"


def comparison_rows(summary: dict[str, Any]) -> list[tuple[str, str, str, float | None, str]]:
    rows = []
    notes = {
        "baseline_1": "pulls through catches until 15 N; fails on every jam, fold or misplacement in our model",
        "baseline_2": "a retry differs when the fold relaxed after the backtrack; misplacements and folds that "
                      "do not relax repeat until 10 backtracks",
        "ours": "failures (docs/glove.md, fourth session): base-to-tip perceived done without an entry (the "
                "right arm hides the opening, eq. (4)'s feature then comes from the grasps), a pull reaching "
                "the wrist with the thumb's opening short of its base while it looks aligned, and robot-hand "
                "contact stops of the grippers in base-to-tip",
    }
    held = summary.get("held_out")

    def ours(kind: str, m: str) -> str:
        s = summary[kind][m]
        text = f"{_fmt(s['successes'], s['trials'])} (seeds {s.get('seeds', '-')})"
        if held:
            h = held[kind][m]
            text += f"; held-out {_fmt(h['successes'], h['trials'])} (seeds {h.get('seeds', '-')})"
        return text

    for m, (k, n) in PAPER["table1"].items():
        s = summary["table1"][m]
        fails = ", ".join(f"{v} {key}" for key, v in s.get("failure_terminations", {}).items()) or "none"
        if held:
            fails += "; held-out: " + (", ".join(f"{v} {key}" for key, v in
                                                 held["table1"][m].get("failure_terminations", {}).items()) or "none")
        rows.append((f"Table I, {m}: successes [{s.get('robot', '-')}]", _fmt(k, n), ours("table1", m),
                     s["success_rate"], f"{notes[m]} (failed trials ended by: {fails})"))
    n5 = {"hybrid": "the 4 N antagonistic tension keeps both fabric sides taut, so the opening follows "
                    "pushes as well as pulls",
          "vision_only": "with slack on the wrist side the final push onto the fingertip does not move the "
                         "opening (our fabric model has no bending stiffness), so failed trials time out or end "
                         "perceived over the fingertip without an entry; the paper's large forces on the hand do "
                         "not appear"}
    for m, (k, n) in PAPER["fig5"].items():
        s = summary["fig5"][m]
        peak = s.get("mean_peak_force_n")
        extra = f"; mean peak end-effector force {peak:.1f} N" if peak is not None else ""
        if held and held["fig5"][m].get("mean_peak_force_n") is not None:
            extra += f" (held-out {held['fig5'][m]['mean_peak_force_n']:.1f} N)"
        rows.append((f"Fig. 5, {m}: successes [{s.get('robot', '-')}]", _fmt(k, n), ours("fig5", m),
                     s["success_rate"], n5[m] + extra))
    return rows


def markdown(summary: dict[str, Any]) -> str:
    lines = ["# Glove dressing (seed 000): paper vs dressbot", "", "| quantity | paper | ours | note |",
             "|---|---|---|---|"]
    for q, p, o, _, note in comparison_rows(summary):
        lines.append(f"| {q} | {p} | {o} | {note} |")
    lines += ["", "## Fig. 4: base-to-tip actions per number of misplaced fingers (valid trials)", "",
              "| misplaced | seeds | trials | valid | counts | max | exceeds n | exceeds not-around |",
              "|---|---|---|---|---|---|---|---|"]
    sets = [("", summary)] + ([(" (held-out)", summary["held_out"])] if "held_out" in summary else [])
    for tag, s in sets:
        for n, v in s["fig4"].items():
            lines.append(f"| {n} | {v.get('seeds', '-')}{tag} | {v['trials']} | {v['valid_trials']} | "
                         f"{v['base_to_tip_counts']} | {v['max']} | {v['exceeds_misplaced']} | "
                         f"{v.get('exceeds_not_around', '')} |")
    lines += ["", "Valid = successful trials in which every base-to-tip succeeded and was selected for a glove finger "
              "that truly was not on its finger (the paper excludes misalignment-detection and controller failures). "
              "For n = 1 the neighbour's own glove finger hangs free, so two glove fingers are not around their "
              "targets.", "", "## Table I: development and held-out seeds", "", table1_markdown(summary)]
    return "\n".join(lines) + "\n"


def figures(records: list[dict[str, Any]], summary: dict[str, Any], out_dir: Path) -> list[tuple[Path, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: list[tuple[Path, str]] = []
    fig, ax = plt.subplots(figsize=(5, 3.2))
    xs = [int(n) for n in summary["fig4"]]
    for n in xs:
        counts = summary["fig4"][str(n)]["base_to_tip_counts"]
        for c in set(counts):
            ax.scatter([n], [c], s=30 + 40 * counts.count(c), color="tab:blue", alpha=0.7)
            ax.annotate(f"{counts.count(c)}", (n, c), xytext=(9, -3), textcoords="offset points", fontsize=8)
    ax.plot([0.5, 4.5], [0.5, 4.5], "k--", lw=0.8, label="actions = misplaced")
    ax.set_xlabel("misplaced glove fingers")
    ax.set_ylabel("base-to-tip actions")
    ax.set_xticks(xs or [1, 2, 3, 4])
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    p = out_dir / "fig4_base_to_tip.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    out.append((p.resolve(), "Fig. 4: base-to-tip actions per number of misplaced fingers (label and marker size: "
                              "valid trials)"))
    fig, axes = plt.subplots(2, 2, figsize=(9, 5), sharex="col")
    for col, m in enumerate(("hybrid", "vision_only")):
        rs = [r for r in records if r["experiment"] == "glove.fig5" and r["method"] == m]
        if not rs:
            continue
        tr = rs[0]["metrics"]["trace"]
        axes[0, col].plot(tr["t_s"], [1000 * e for e in tr["visual_error_m"]])
        axes[0, col].set_title(f"{m} (seed {rs[0]['seed']}, {'success' if rs[0]['success'] else 'failure'})")
        axes[0, col].set_ylabel("visual error [mm]")
        axes[1, col].plot(tr["t_s"], tr["force_left_n"], label="left (wrist)")
        axes[1, col].plot(tr["t_s"], tr["force_right_n"], label="right (fingertip)")
        axes[1, col].set_ylabel("|F| [N]")
        axes[1, col].set_xlabel("t [s]")
        axes[1, col].legend(fontsize=8)
    fig.tight_layout()
    p = out_dir / "fig5_force_vision.png"
    fig.savefig(p, dpi=120)
    plt.close(fig)
    out.append((p.resolve(), "Fig. 5: visual error and end-effector forces, hybrid force-vision vs vision only"))
    return out


def run_bench(plan: BenchPlan, out_dir: Path, progress: bool = True, n_workers: int | None = None,
              resume: bool = True) -> tuple[dict[str, Any], list[dict[str, Any]], list[tuple[Path, str]]]:
    """Run every trial of ``plan`` and write the JSON summary, trial table, markdown and figures."""
    out_dir.mkdir(parents=True, exist_ok=True)
    stream = out_dir / "trials.jsonl"
    if not resume and stream.exists():
        stream.unlink()
    records = run_trials(trial_fn, specs(plan), stream_path=stream, n_workers=n_workers, desc="glove",
                         progress=progress)
    summary = summarise(records)
    write_json(out_dir / "summary.json", summary)
    slim = [{k: v for k, v in r.items() if k != "metrics"} | {"terminated": r["metrics"].get("terminated", "")}
            for r in records]
    write_table(slim, out_dir / "trials.csv")
    write_atomic(out_dir / "comparison.md", markdown(summary))
    figs = figures(records, summary, out_dir)
    return summary, records, figs

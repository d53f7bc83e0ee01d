"""``dressbot jacket bench``: Table II, Fig. 4 and end-to-end jacket trials (seed 003), written to ``out/jacket``.

Profiles: ``tiny`` (tests, seconds), ``quick`` (default, a few minutes on 2 cores), ``full`` (the paper's
image counts: 30/300/1000/3000 training images x depth 10/20, 4 x 500 test images).

Trials run on development seeds and, for ``quick`` and ``full``, on the same number of held-out seeds
(``HELD_OUT_SEED_OFFSET`` above them; no design or parameter choice looks at them), side by side.
"""

from __future__ import annotations

import logging
import math
import pickle
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import DressbotError, PerceptionError
from dressbot.core.io import write_atomic, write_json
from dressbot.experiments.runner import TrialResult, TrialSpec, run_trials, success_summary, write_table
from dressbot.perception.body_parts import UpperBodyPoseEstimator
from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.dataset import DatasetConfig, generate_frames
from dressbot.tasks.jacket.plan import MODES
from dressbot.tasks.jacket.table2 import PROFILES, Table2Result, calibrate_head, movement_models, run_table2
from dressbot.tasks.jacket.topview import DEFAULT_BODY_SIZE, TopViewCameraConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrialProtocol:
    """Jacket trials of one profile: limitation levels x modes x seeds; frames of the Motion A session.

    ``oracle_modes`` run again with the true part labels in place of the forest's (ablation, method
    name ``<mode>+oracle``). ``held_out``: every trial also runs on a held-out seed.
    """

    limitations: tuple[float, ...]
    modes: tuple[str, ...]
    seeds: int
    user_frames: int
    workers: int
    oracle_modes: tuple[str, ...] = ()
    held_out: bool = False


TRIALS: dict[str, TrialProtocol] = {
    "tiny": TrialProtocol((0.5,), ("personalised", "naive"), 1, 30, 1),
    "quick": TrialProtocol((0.0, 0.5, 1.0), MODES, 2, 100, 2, ("personalised", "naive"), held_out=True),
    "full": TrialProtocol((0.0, 0.25, 0.5, 0.75, 1.0), MODES, 10, 500, 2, MODES, held_out=True),
}

#: held-out trial seeds are the development seeds plus this (development seeds stay below it)
HELD_OUT_SEED_OFFSET = 50_000


def trial_seed(bench_seed: int, limitation_index: int, repeat: int, held_out: bool = False) -> int:
    """Seed of one trial: ``bench_seed * 100000 + 1000 * limitation_index + repeat`` (+ the held-out offset)."""
    return bench_seed * 100_000 + 1000 * limitation_index + repeat + (HELD_OUT_SEED_OFFSET if held_out else 0)


def user_name(limitation: float, oracle: bool = False) -> str:
    """Profile name of the simulated user with a right-arm limitation level (``_oracle``: true labels)."""
    return f"sim_user_lim{int(round(100 * limitation)):03d}" + ("_oracle" if oracle else "")


def build_user_profiles(t2: Table2Result, protocol: TrialProtocol, store_path: Path, seed: int = 0,
                        progress: bool = False) -> dict[str, Any]:
    """Motion A session per simulated user -> estimated joints -> FJ models stored in the profile store."""
    from dressbot.usermodel.profiles import update_profile
    from dressbot.usermodel.store import ProfileStore

    cam = TopViewCameraConfig()
    store = ProfileStore(store_path)
    est = UpperBodyPoseEstimator(t2.forest, cam.K(), cam.T_robot_camera(), calibrate_head(cam, DEFAULT_BODY_SIZE))
    from dressbot.perception.body_parts import extract_foreground, extract_joints

    K, T = cam.K(), cam.T_robot_camera()
    out: dict[str, Any] = {}
    for i, lim in enumerate(protocol.limitations):
        J, J_oracle = [], []
        data = DatasetConfig(n_frames=protocol.user_frames, motion="A", right_limitation=lim,
                             body_sizes=(DEFAULT_BODY_SIZE,), seed=seed * 1000 + 500 + i, camera=cam)
        for f, _ in generate_frames(data):
            dep, fg = extract_foreground(f.depth_m, K, T, est.head)
            J_oracle.append(extract_joints(np.where(fg, f.label, -1), dep, K, T).p_robot_m)
            try:
                J.append(est.estimate(f.depth_m).p_robot_m)
            except PerceptionError:  # empty foreground
                continue
        for oracle, JJ in ((False, J), (True, J_oracle)):
            payload = update_profile(store, user_name(lim, oracle), np.array(JJ), seed=seed)
            m = payload["models"]["r_hand"]
            out[user_name(lim, oracle)] = {
                "limitation": lim, "frames": len(JJ),
                "r_hand_seen": int(np.sum(np.all(np.isfinite(np.array(JJ)[:, 7]), axis=1))) if JJ else 0,
                "r_hand_components": None if m is None else len(m["weights"]),
                "r_hand_weights": None if m is None else m["weights"]}
    return out


def jacket_trial(spec: TrialSpec) -> TrialResult:
    """Top-level trial function for the runner (loads the forest and the user's profile)."""
    from dressbot.tasks.jacket.trial import TrialConfig, run_trial
    from dressbot.usermodel.profiles import load_joint_model
    from dressbot.usermodel.store import ProfileStore

    p = spec.params
    with open(p["forest_path"], "rb") as fh:
        forest = pickle.load(fh)  # noqa: S301 - our own file, written by this bench
    w: np.ndarray | None = None
    mu: np.ndarray | None = None
    try:
        m = load_joint_model(ProfileStore(p["store_path"]), p["user"], "r_hand")
        w, mu = m.weights, m.means
    except DressbotError:  # no model: the personalised modes then place naively (recorded)
        log.warning("no right-hand model for %s", p["user"])
    oracle = spec.method.endswith("+oracle")
    cfg = TrialConfig(mode=spec.method.removesuffix("+oracle"), right_limitation=float(p["limitation"]),
                      oracle_labels=oracle, robot=str(p.get("robot", "sim")))
    return run_trial(spec.seed, cfg, forest, w, mu)


def _fig4(t2: Table2Result, path: Path) -> None:
    """Fig. 4: per-joint GMM movement spaces of Motions A-D, ellipsoids with transparency by weight."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    models = movement_models(t2.joints_camera)
    colours = plt.cm.tab10(np.arange(8))
    fig = plt.figure(figsize=(12, 10))
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    for i, (motion, gms) in enumerate(models.items()):
        ax = fig.add_subplot(2, 2, i + 1, projection="3d")
        for k, g in enumerate(gms):
            if g is None:
                continue
            for w, mu, cov in zip(g.weights_, g.means_, g.covariances_, strict=True):
                evals, evecs = np.linalg.eigh(cov)
                E = sphere @ (evecs * np.sqrt(np.maximum(evals, 0)) * 2.0).T + mu  # 2-sigma ellipsoid
                ax.plot_surface(E[..., 0], E[..., 2], -E[..., 1], color=colours[k], alpha=float(0.15 + 0.7 * w),
                                linewidth=0)
            ax.plot([], [], color=colours[k], label=PARTS[k].replace("_", " "))
        ax.set_title(f"Motion {motion}")
        ax.set_xlabel("x cam [m]")
        ax.set_ylabel("z cam [m]")
        ax.set_zlabel("-y cam [m]")
        if i == 0 and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Movement spaces of the eight joints (camera frame), transparency by mixture weight")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def jacket_summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Success, time, minimum arm distance and offset per mode and limitation level."""
    out: dict[str, Any] = {"by_mode": {}, "by_mode_and_limitation": {}}
    modes = sorted({r["method"] for r in records})
    for mode in modes:
        rs = [r for r in records if r["method"] == mode]
        out["by_mode"][mode] = _group(rs)
        for lim in sorted({r["params"]["limitation"] for r in rs}):
            out["by_mode_and_limitation"][f"{mode}@{lim:g}"] = _group([r for r in rs
                                                                      if r["params"]["limitation"] == lim])
    dists = [r["metrics"].get("min_arm_distance_m") for r in records]
    dists = [d for d in dists if d is not None and math.isfinite(d)]
    out["min_arm_distance_m"] = min(dists) if dists else None
    out["trials"] = len(records)
    return out


def _group(rs: list[dict[str, Any]]) -> dict[str, Any]:
    s = success_summary(rs)
    ok = [r for r in rs if r["success"]]
    fails: dict[str, int] = {}
    for r in rs:
        if not r["success"]:
            ev = [e[1] for e in r["events"]]
            why = r["metrics"].get("failure") or next((e for e in reversed(ev) if e in (
                "armhole_out_of_reach", "left_arm_missed")), None) or ("right_not_done"
                                                                   if not r["metrics"].get("right_done") else "other")
            fails[why] = fails.get(why, 0) + 1
    offs = [r["metrics"]["offset_m"] for r in rs if "offset_m" in r["metrics"]]
    md = [r["metrics"]["min_arm_distance_m"] for r in rs if "min_arm_distance_m" in r["metrics"]]
    return {**s, "mean_time_s": float(np.mean([r["time_s"] for r in ok])) if ok else None,
            "mean_offset_m": float(np.mean(offs)) if offs else None,
            "min_arm_distance_m": float(np.min(md)) if md else None, "failures": fails}


def run_bench(profile: str = "quick", out_dir: Path = Path("out/jacket"), progress: bool = False,
              seed: int = 0, robot: str = "sim") -> dict[str, Any]:
    """Run the whole seed-003 evaluation of ``profile`` on robot backend ``robot`` (``sim``/``kinematic``);
    writes outputs and returns the JSON summary."""
    from dressbot.core.errors import InputError
    from dressbot.tasks.jacket import ROBOT_BACKENDS

    if profile not in PROFILES:
        raise InputError(f"profile: {profile!r} is not one of {', '.join(PROFILES)}")
    if robot not in ROBOT_BACKENDS:
        raise InputError(f"robot: {robot!r} is not one of {', '.join(ROBOT_BACKENDS)}")
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cfg = PROFILES[profile]
    t2 = run_table2(cfg, progress=progress)
    table2 = [{"images": r["images"], "depth": r["depth"], "accuracy": r["accuracy"],
               "paper_accuracy": r["paper_accuracy"], "train_time_s": r["train_time_s"], "nodes": r["nodes"],
               "accuracy_per_motion": r["accuracy_per_motion"]} for r in t2.rows]
    write_table(table2, out_dir / "table2.csv")
    _fig4(t2, out_dir / "fig4_movement_spaces.png")
    forest_path = out_dir / "forest.pkl"
    with open(forest_path, "wb") as fh:
        pickle.dump(t2.forest, fh)
    protocol = TRIALS[profile]
    store_path = out_dir / "profiles.sqlite3"
    for stale in (store_path, Path(f"{store_path}-wal"), Path(f"{store_path}-shm")):
        if stale.exists():
            stale.unlink()  # a fresh store per bench run: profiles would otherwise accumulate runs
    users = build_user_profiles(t2, protocol, store_path, seed, progress)
    methods = [*protocol.modes, *(f"{m}+oracle" for m in protocol.oracle_modes)]
    seed_sets = [False, True] if protocol.held_out else [False]
    specs = [TrialSpec("jacket.e2e", method, trial_seed(seed, i, s, held_out),
                       {"limitation": lim, "user": user_name(lim, method.endswith("+oracle")),
                        "forest_path": str(forest_path), "store_path": str(store_path), "robot": robot,
                        "held_out": held_out})
             for held_out in seed_sets for i, lim in enumerate(protocol.limitations) for method in methods
             for s in range(protocol.seeds)]
    stream = out_dir / f"trials_{profile}.jsonl"
    if stream.exists():
        stream.unlink()  # the forest was retrained: old trials are not comparable
    records = run_trials(jacket_trial, specs, stream_path=stream, n_workers=protocol.workers,
                         desc="jacket trials", progress=progress)
    jacket = jacket_summary([r for r in records if not r["params"].get("held_out")])
    jacket["users"] = users
    jacket["robot"] = robot
    held = [r for r in records if r["params"].get("held_out")]
    summary = {"profile": profile, "robot": robot, "table2": table2, "jacket": jacket,
               "jacket_held_out": jacket_summary(held) if held else None,
               "timings_s": {**t2.timings_s, "total_s": time.perf_counter() - t0},
               "outputs": ["table2.csv", "fig4_movement_spaces.png", f"trials_{profile}.jsonl", "comparison.md"]}
    write_json(out_dir / "summary.json", summary)
    write_atomic(out_dir / "comparison.md", comparison_markdown(summary))
    return summary


def comparison_markdown(summary: dict[str, Any]) -> str:
    """The markdown comparison with the paper."""
    lines = ["# Seed 003 (personalised jacket dressing): ours vs the paper", "",
             f"Profile: `{summary['profile']}`.", "", "## Table II: per-pixel classification accuracy", "",
             "| training images | tree depth | ours | paper |", "|---:|---:|---:|---:|"]
    for r in summary["table2"]:
        paper = f"{100 * r['paper_accuracy']:.2f} %" if r["paper_accuracy"] is not None else "-"
        lines.append(f"| {r['images']} | {r['depth']} | {100 * r['accuracy']:.2f} % | {paper} |")
    j = summary["jacket"]
    h = summary.get("jacket_held_out")
    lines += ["", f"## End-to-end jacket trials (Baxter, robot backend `{summary.get('robot', 'sim')}`)", "",
              "Development seeds" + (" and held-out seeds side by side (held-out: dev + "
                                     f"{HELD_OUT_SEED_OFFSET})." if h else "."), "",
              "| mode | success | held-out success | mean time [s] | mean step-2 offset [m] | min arm distance [m] "
              "| failures | held-out failures |", "|---|---:|---:|---:|---:|---:|---|---|"]
    for mode, g in j["by_mode"].items():
        t = f"{g['mean_time_s']:.1f}" if g["mean_time_s"] is not None else "-"
        off = f"{g['mean_offset_m']:.3f}" if g["mean_offset_m"] is not None else "-"
        md = f"{g['min_arm_distance_m']:.3f}" if g["min_arm_distance_m"] is not None else "-"
        hg = h["by_mode"].get(mode) if h else None
        hs = f"{hg['successes']}/{hg['trials']}" if hg else "-"
        lines.append(f"| {mode} | {g['successes']}/{g['trials']} | {hs} | {t} | {off} | {md} | {g['failures']} "
                     f"| {hg['failures'] if hg else '-'} |")
    lines += ["", "The paper reports two users dressed successfully (qualitative, Fig. 5); no success rate.", ""]
    return "\n".join(lines)

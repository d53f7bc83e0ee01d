"""Speed and path length of the image-space opening-object planner (issue 17, item 1).

Run on demand: ``.venv/bin/python benchmarks/bench_planner.py [--seeds 5] [--ompl-glove 12] [--json out.json]``.

Problems: a 481 x 481 mask with two rectangles between start and goal (the glove camera's width),
and the recorded glove problems of ``benchmarks/data/glove_planner_problems.npz`` (base-to-tip
problems met by glove trials, including the finger-channel problem and the one that crashed OMPL
2.0.1's AORRTC; ``--record`` regenerates them). For each problem, in the same process:

* the exact shortest path (``planning/visibility.py``, a visibility graph over the mask's corners);
* ours: ``plan_opening_path`` with ``BiRRTstar`` (two-box problem: the default configuration; glove
  problems: the glove's ``PlannerConfig``), over several seeds; the two-box plans are timed cold
  (the clearance field is rebuilt for every plan), the glove plans warm (a glove world plans every
  finger on one mask, and the field is cached by content);
* today's: the same call with OMPL's AORRTC (Python validity callbacks, half-pixel motion steps,
  the glove's 20000 + 1500 iterations);
* the reference: OMPL's RRT* with a 1 s budget of CPU time on the problem stated in continuous
  coordinates (two-box problem: the boxes themselves, OMPL's default motion resolution of 1 % of the
  extent, 6.8 px, as the boxes are 50 px wide; glove problems: the pixel squares, point validity by
  rounding, motions checked every 0.5 px as today's planner does), on a subset of the glove problems.

Printed: path length / exact optimum, plan time, and time ratios against the references measured in
this run. Times are CPU times of this process (``time.process_time``; single-threaded work, so equal
to wall time on an idle machine): the 2-core machine this runs on is shared, and wall time there
measures the neighbours (the load average is printed). Targets (issue 17): within 1 % of the
shortest path, <= 100 ms per plan, >= 10x faster than today, no solution lost on the recorded problems.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import PlanningError
from dressbot.planning.image_planner import (
    ImagePlannerConfig,
    OpeningObject,
    clear_field_cache,
    densify,
    plan_opening_path,
)
from dressbot.planning.visibility import shortest_opening_path
from dressbot.tasks.glove.config import PlannerConfig

DATA = Path(__file__).parent / "data" / "glove_planner_problems.npz"
#: rows r0:r1, columns c0:c1 of the two rectangles of the 481 x 481 problem
TWO_BOXES = ((100, 300, 150, 200), (200, 400, 280, 330))


@dataclass
class Problem:
    name: str
    mask: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    offset: np.ndarray
    boxes: tuple[tuple[int, int, int, int], ...] | None = None  # set: stated by rectangles


def two_boxes_problem() -> Problem:
    mask = np.zeros((481, 481), dtype=bool)
    for r0, r1, c0, c1 in TWO_BOXES:
        mask[r0:r1, c0:c1] = True
    return Problem("two_boxes_481", mask, np.array([60.0, 240.0]), np.array([420.0, 240.0]), np.array([0.0, 6.0]),
                   TWO_BOXES)


def glove_problems(path: Path = DATA) -> list[Problem]:
    d = np.load(path)
    mask = np.unpackbits(d["mask_bits"])[: int(np.prod(d["shape"]))].reshape(d["shape"]).astype(bool)
    return [Problem(f"{d['source'][k]}#{k}", mask, d["start_px"][k], d["goal_px"][k], d["offset_px"][k])
            for k in range(len(d["start_px"]))]


#: today's glove planner (main before issue 17): OMPL AORRTC, 20000 iterations to a first path + 1500
TODAY = ImagePlannerConfig(planner="AORRTC", iterations=20000, refine_iterations=1500, range_px=25.0,
                           validity_resolution=0.004)


def glove_config() -> ImagePlannerConfig:
    """The glove's planner settings (``tasks/glove/config.py``)."""
    pc = PlannerConfig()
    return ImagePlannerConfig(planner=pc.planner, iterations=pc.iterations, refine_iterations=pc.refine_iterations,
                              range_px=pc.range_px, validity_resolution=pc.validity_resolution)


def valid_dense(p: Problem, waypoints: np.ndarray, step_px: float = 0.02) -> bool:
    obj = OpeningObject(p.mask, p.offset)
    return all(obj.valid(*q) for q in densify(waypoints, step_px))


def plan_timed(p: Problem, cfg: ImagePlannerConfig, seed: int, cold: bool) -> tuple[float, float, np.ndarray | None]:
    """(CPU time [s], length [px] or nan, waypoints or None) of one plan_opening_path call."""
    if cold:
        clear_field_cache()
    t = time.process_time()
    try:
        path = plan_opening_path(p.mask, p.start, p.goal, p.offset, cfg, seed=seed)
    except PlanningError:
        return time.process_time() - t, math.nan, None
    return time.process_time() - t, path.length_px, path.waypoints_px


def ompl_rrtstar(p: Problem, seed: int, budget_s: float = 1.0, resolution_px: float | None = None
                 ) -> tuple[float, bool]:
    """OMPL RRT* on the problem in continuous coordinates for ``budget_s`` of CPU time; (length or nan, valid)."""
    import ompl.base as ob
    import ompl.geometric as og
    import ompl.util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed + 1)
    H, W = p.mask.shape
    du, dv = abs(float(p.offset[0])), abs(float(p.offset[1]))
    lo, hi = (-0.5 + du, -0.5 + dv), (W - 0.5 - du, H - 0.5 - dv)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for k in range(2):
        bounds.setLow(k, lo[k])
        bounds.setHigh(k, hi[k])
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    o0, o1 = float(p.offset[0]), float(p.offset[1])
    if p.boxes is not None:
        rects = [(c0 - 0.5, r0 - 0.5, c1 - 0.5, r1 - 0.5) for r0, r1, c0, c1 in p.boxes]

        def point_free(x: float, y: float) -> bool:
            if not (-0.5 < x < W - 0.5 and -0.5 < y < H - 0.5):
                return False
            return not any(x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in rects)

        si.setStateValidityChecker(lambda s: point_free(s[0] + o0, s[1] + o1) and point_free(s[0] - o0, s[1] - o1))
    else:
        obj = OpeningObject(p.mask, p.offset)
        si.setStateValidityChecker(lambda s: obj.valid(s[0], s[1]))
    if resolution_px is not None:  # else OMPL's default, 1 % of the space's extent
        si.setStateValidityCheckingResolution(resolution_px / si.getMaximumExtent())
    si.setup()
    pdef = ob.ProblemDefinition(si)
    s0, s1 = space.allocState(), space.allocState()
    s0[0], s0[1] = float(p.start[0]), float(p.start[1])
    s1[0], s1[1] = float(p.goal[0]), float(p.goal[1])
    pdef.setStartAndGoalStates(s0, s1)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = og.RRTstar(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.process_time()
    status = planner.solve(ob.PlannerTerminationCondition(lambda: time.process_time() - t0 > budget_s))
    if str(status) != "Exact solution":
        return math.nan, False
    path = pdef.getSolutionPath()
    pts = np.array([[st[0], st[1]] for st in path.getStates()], dtype=float)
    return float(path.length()), valid_dense(p, pts)


def _stats(x: list[float]) -> dict[str, float]:
    a = np.asarray(x, dtype=float)
    a = a[np.isfinite(a)]
    if not len(a):
        return {"median": math.nan, "p95": math.nan, "max": math.nan}
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "max": float(a.max())}


def bench_two_boxes(seeds: int, today: bool, ompl_seeds: int) -> dict[str, Any]:
    p = two_boxes_problem()
    exact = shortest_opening_path(p.mask, p.start, p.goal, p.offset)[1]
    ours = [plan_timed(p, ImagePlannerConfig(), s, cold=True) for s in range(seeds)]
    out: dict[str, Any] = {"exact_px": exact,
                           "ours_ms": [1e3 * t for t, _, _ in ours], "ours_ratio": [L / exact for _, L, _ in ours],
                           "ours_valid": all(w is not None and valid_dense(p, w) for _, _, w in ours)}
    if today:
        tod = [plan_timed(p, TODAY, s, cold=True) for s in range(min(seeds, 3))]
        out["today_ms"] = [1e3 * t for t, _, _ in tod]
        out["today_ratio"] = [L / exact for _, L, _ in tod]
    rrt = [ompl_rrtstar(p, s) for s in range(ompl_seeds)]
    out["rrtstar_1s_ratio"] = [L / exact for L, _ in rrt]
    out["rrtstar_1s_valid"] = [v for _, v in rrt]
    return out


def bench_glove(seeds: int, today: bool, ompl_n: int) -> dict[str, Any]:
    problems = glove_problems()
    ours_cfg = glove_config()
    plan_timed(problems[0], ours_cfg, 0, cold=True)  # the mask's clearance field, built once as in a glove world
    rows = []
    pick = set(np.linspace(0, len(problems) - 1, max(ompl_n - 2, 0)).round().astype(int).tolist())
    pick |= {k for k, q in enumerate(problems) if q.name.startswith("saved/")}
    for k, p in enumerate(problems):
        try:
            exact = shortest_opening_path(p.mask, p.start, p.goal, p.offset)[1]
        except PlanningError:
            exact = math.nan
        ours = [plan_timed(p, ours_cfg, s, cold=False) for s in range(seeds)]
        row: dict[str, Any] = {"name": p.name, "exact_px": exact,
                               "ours_ms": [1e3 * t for t, _, _ in ours], "ours_len": [L for _, L, _ in ours],
                               "ours_valid": all(w is None or valid_dense(p, w) for _, _, w in ours)}
        if today:
            tod = [plan_timed(p, TODAY, s, cold=False) for s in range(1)]
            row["today_ms"] = [1e3 * t for t, _, _ in tod]
            row["today_len"] = [L for _, L, _ in tod]
        if k in pick:
            rrt = [ompl_rrtstar(p, 0, resolution_px=0.5)]
            row["rrtstar_1s_len"] = [L for L, _ in rrt]
            row["rrtstar_1s_valid"] = [v for _, v in rrt]
        rows.append(row)
    return {"problems": rows}


def report_two_boxes(r: dict[str, Any]) -> None:
    print(f"\n== 481 x 481, two rectangles (exact shortest path {r['exact_px']:.3f} px) ==")
    o = _stats(r["ours_ms"])
    print(f"ours (BiRRTstar, default config, cold)  length/exact median {np.median(r['ours_ratio']):.5f} "
          f"max {max(r['ours_ratio']):.5f}; time median {o['median']:.1f} ms max {o['max']:.1f} ms; "
          f"valid at 0.02 px: {r['ours_valid']}")
    if "today_ms" in r:
        t = _stats(r["today_ms"])
        print(f"today (OMPL AORRTC, glove budget)       length/exact median {np.median(r['today_ratio']):.5f}; "
              f"time median {t['median']:.0f} ms -> ours is {t['median'] / o['median']:.0f}x faster")
    rr = [x for x in r["rrtstar_1s_ratio"] if np.isfinite(x)]
    if rr:
        print(f"OMPL RRT* 1 s CPU, continuous             length/exact median {np.median(rr):.5f} "
              f"(ours/RRT* {np.median(r['ours_ratio']) / np.median(rr):.5f}); ours takes "
              f"{o['median'] / 1000.0:.3f} of its budget; its paths valid at 0.02 px: {r['rrtstar_1s_valid']}")


def report_glove(r: dict[str, Any]) -> None:
    rows = r["problems"]
    reach = [x for x in rows if np.isfinite(x["exact_px"])]
    print(f"\n== recorded glove problems: {len(rows)} ({len(rows) - len(reach)} provably unreachable: "
          f"the exact visibility graph finds no path) ==")
    ratios = [L / x["exact_px"] for x in reach for L in x["ours_len"]]
    lost = [(x["name"], s) for x in reach for s, L in enumerate(x["ours_len"]) if not np.isfinite(L)]
    times = [t for x in rows for t in x["ours_ms"]]
    t_reach = [t for x in reach for t in x["ours_ms"]]
    t_unreach = [t for x in rows if not np.isfinite(x["exact_px"]) for t in x["ours_ms"]]
    s, tt = _stats(ratios), _stats(t_reach)
    print(f"ours (BiRRTstar, glove budget, {len(rows[0]['ours_ms'])} seeds): lost {len(lost)} {lost[:5]}; "
          f"length/exact median {s['median']:.5f} p95 {s['p95']:.5f} max {s['max']:.5f}; "
          f"time median {tt['median']:.1f} p95 {tt['p95']:.1f} max {tt['max']:.1f} ms"
          + (f"; unreachable: {_stats(t_unreach)['median']:.1f} ms to give up" if t_unreach else "")
          + f"; all paths valid at 0.02 px: {all(x['ours_valid'] for x in rows)}")
    if "today_ms" in rows[0]:
        tl = [(x["name"]) for x in reach if not np.isfinite(x["today_len"][0])]
        tr = [x["today_len"][0] / x["exact_px"] for x in reach if np.isfinite(x["today_len"][0])]
        td = _stats([t for x in rows for t in x["today_ms"]])
        print(f"today (AORRTC, glove budget, 1 seed): lost {len(tl)} of {len(reach)} reachable; length/exact median "
              f"{np.median(tr):.5f} min {min(tr):.5f} max {max(tr):.5f} (below 1: corners cut between its "
              f"half-pixel motion checks); time median {td['median']:.0f} ms -> ours "
              f"{td['median'] / _stats(times)['median']:.0f}x faster")
    print(f"{'problem':<28} {'exact px':>9} {'ours/exact':>11} {'ours ms':>8} {'RRT*1s/exact':>13} "
          f"{'RRT* valid':>10} {'today/exact':>11} {'today ms':>9}")
    for x in rows:
        if "rrtstar_1s_len" not in x:
            continue
        e = x["exact_px"]
        ours = np.nanmedian(x["ours_len"]) / e if np.isfinite(e) and np.any(np.isfinite(x["ours_len"])) else math.nan
        rr = x["rrtstar_1s_len"][0] / e if np.isfinite(e) else math.nan
        tod = x["today_len"][0] / e if "today_len" in x and np.isfinite(e) else math.nan
        print(f"{x['name']:<28} {e:9.3f} {ours:11.5f} {np.median(x['ours_ms']):8.1f} {rr:13.5f} "
              f"{str(x['rrtstar_1s_valid'][0]):>10} {tod:11.5f} {np.median(x.get('today_ms', [math.nan])):9.0f}")


def record(out: Path, table1_seeds: int, misplaced_seeds: int) -> None:
    """Re-run glove trials and save every non-trivial base-to-tip problem they plan (``--record``)."""
    import dressbot.tasks.glove.primitives as prim
    from dressbot.experiments.runner import TrialSpec
    from dressbot.tasks.glove.trial import trial_fn

    seen: dict[bytes, dict[str, Any]] = {}
    orig = prim.plan_opening_path
    source = [""]

    def recorder(mask, start, goal, offset, config=None, seed=1):  # type: ignore[no-untyped-def]
        obj = OpeningObject(mask, offset)
        key = np.concatenate([np.ravel(start), np.ravel(goal), np.ravel(offset)]).round(9).tobytes()
        if not obj.segment_valid(np.asarray(start, float), np.asarray(goal, float)) and key not in seen:
            seen[key] = {"mask": np.asarray(mask, bool).copy(), "start": start, "goal": goal, "offset": offset,
                         "seed": seed, "source": source[0]}
        return orig(mask, start, goal, offset, config, seed)

    prim.plan_opening_path = recorder  # type: ignore[assignment]
    try:
        for scen, robot, n in (("table1", "kinematic", table1_seeds), ("table1", "sim", table1_seeds),
                               ("misplaced", "kinematic", misplaced_seeds)):
            source[0] = f"{scen}{'3' if scen == 'misplaced' else ''}/{robot}"
            for s in range(n):
                params: dict[str, Any] = {"scenario": scen, "robot": robot}
                if scen == "misplaced":
                    params["n"] = 3
                trial_fn(TrialSpec("record", "ours", s, params))
    finally:
        prim.plan_opening_path = orig  # type: ignore[assignment]
    probs = list(seen.values())
    masks = {p["mask"].tobytes() for p in probs}
    if len(masks) != 1:
        raise SystemExit(f"expected one hand mask across trials, got {len(masks)}")
    m = probs[0]["mask"]
    np.savez_compressed(out, mask_bits=np.packbits(m.ravel()), shape=np.array(m.shape),
                        start_px=np.array([p["start"] for p in probs]), goal_px=np.array([p["goal"] for p in probs]),
                        offset_px=np.array([p["offset"] for p in probs]), seed=np.array([p["seed"] for p in probs]),
                        source=np.array([p["source"] for p in probs]), recorded_ok=-np.ones(len(probs), dtype=int),
                        note=np.array("recorded by benchmarks/bench_planner.py --record"))
    print(f"saved {len(probs)} problems to {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds of our planner per problem")
    ap.add_argument("--ompl-seeds", type=int, default=3, help="seeds of OMPL RRT* (1 s each) on the two-box problem")
    ap.add_argument("--ompl-glove", type=int, default=12, help="glove problems that also get OMPL RRT* 1 s")
    ap.add_argument("--no-today", action="store_true", help="skip today's OMPL AORRTC planner")
    ap.add_argument("--json", type=Path, help="write the raw numbers here")
    ap.add_argument("--record", type=Path, help="re-record the glove problems into this .npz and stop")
    args = ap.parse_args()
    if args.record:
        record(args.record, 30, 15)
        return
    import os

    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    p = two_boxes_problem()
    t, tw = time.process_time(), time.perf_counter()
    plan_opening_path(p.mask, p.start, p.goal, p.offset, seed=0)
    print(f"first plan in this process (loads the compiled kernels): {time.process_time() - t:.2f} s CPU, "
          f"{time.perf_counter() - tw:.2f} s wall")
    shortest_opening_path(p.mask[:50, :50], (1.0, 1.0), (40.0, 40.0), (0.0, 0.0))  # compile the reference
    two = bench_two_boxes(args.seeds, not args.no_today, args.ompl_seeds)
    report_two_boxes(two)
    glove = bench_glove(max(1, min(args.seeds, 3)), not args.no_today, args.ompl_glove)
    report_glove(glove)
    if args.json:
        args.json.write_text(json.dumps({"two_boxes": two, "glove": glove}, indent=1, default=float))


if __name__ == "__main__":
    main()

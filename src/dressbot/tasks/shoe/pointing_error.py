"""Which part of the forearm ray's error picks the wrong shoe, with and without Algorithm 1 (issue 16 item c).

For each gesture of a study's simulated participants (``SimulatedUser.point_at``: eye-fingertip aiming plus
motor scatter, no Kinect noise), the target on the shoe plane is ``elbow + d (cos theta, sin theta)`` with

- ``theta`` raw (``theta^u``, the elbow->wrist azimuth) or Algorithm 1's (``theta^c = A theta^u + B``,
  eq. (8), fitted on one gesture per shoe in the calibration order, as in the study), and
- ``d`` raw (eq. (9) as we read it: the eq. (2) target's distance from the elbow) or the true elbow->shoe
  distance,

and the shoe picked is eq. (3)'s nearest. The four cells separate the azimuth from the distance: group 1
is (raw, raw), Algorithm 1 is (corrected, raw). Run: ``python -m dressbot.tasks.shoe.pointing_error 0 1 2``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from typing import Any

import numpy as np

from dressbot.core.errors import PerceptionError
from dressbot.core.rng import substream
from dressbot.hri.pointing import closest_shoe, elevation_angle, pointing_target, shoe_angle, user_angle
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.personalization import fit_calibration, fit_elevation

#: the four cells (azimuth, distance), and the labelled elevation extension (``Calibration.use_elevation``:
#: the azimuth of eq. (8) with the corrected elevation, beyond the paper)
CELLS = ("raw", "alg1", "raw_az_true_d", "alg1_true_d", "elevation")
#: the shoes the study's participants ask for (``study.REQUESTED_SHOES``)
TEST_SHOES = ("blue", "green")


def _gesture(user: Any, target: np.ndarray, base_z_m: float) -> tuple[np.ndarray, np.ndarray]:
    user.point_at(target)
    g = user.gesture
    off = np.array([0.0, 0.0, base_z_m])
    return np.asarray(g.elbow) - off, np.asarray(g.wrist) - off


def wrong_shoe_cells(study_seed: int, participants: int = 12, gestures: int = 40,
                     config: AssistConfig | None = None) -> dict[str, float]:
    """One study seed's participants: the fraction of gestures that pick the wrong shoe in each of
    :data:`CELLS`; the median |azimuth error| raw and after Algorithm 1 [deg]; the median ratio of the
    ray's distance to the true one; the fraction of rays that miss the plane (wrong in the raw-distance
    cells); the median signed raw azimuth error [deg] (positive: counter-clockwise); and the fraction of
    wrong picks (raw distance) that are a shoe further along the row than the one pointed at."""
    from dressbot.tasks.shoe.participants import SimulatedUser, make_participants

    cfg = config or AssistConfig()
    sc = cfg.scene
    shoes = {c: np.asarray(p, dtype=float) for c, p in sc.shoe_positions().items()}
    h = float(np.mean([p[2] for p in shoes.values()]))
    order = list(sc.colors)
    wrong = dict.fromkeys(CELLS, 0)
    n = 0
    az_raw: list[float] = []
    az_c: list[float] = []
    signed: list[float] = []
    ratio: list[float] = []
    further: list[bool] = []
    for p in make_participants(study_seed, participants):
        user = SimulatedUser(p, {}, cfg, substream(p.seed, "pointing_error"))
        tu, tc, pu, pc = [], [], [], []
        for c in order:  # Algorithm 1: one gesture per shoe in the calibration order
            e, w = _gesture(user, shoes[c], sc.robot_base_z_m)
            tu.append(user_angle(e, w))
            tc.append(shoe_angle(e, shoes[c]))
            pu.append(elevation_angle(e, w))
            pc.append(elevation_angle(e, shoes[c]))
        cal = fit_calibration(tu, tc)
        ea, eb = fit_elevation(pu, pc)
        cal_e = replace(cal, elev_a=ea, elev_b_rad=eb, use_elevation=True)
        for c in TEST_SHOES:
            for _ in range(gestures):
                e, w = _gesture(user, shoes[c], sc.robot_base_z_m)
                th_u = user_angle(e, w)
                th_c = cal.correct(th_u)
                d_true = math.hypot(*(shoes[c] - e)[:2])
                try:
                    p_t = pointing_target(e, w, h)
                    d_raw: float | None = math.hypot(*(p_t - e)[:2])
                except PerceptionError:
                    d_raw = None
                n += 1
                for cell, th, d in (("raw", th_u, d_raw), ("alg1", th_c, d_raw), ("raw_az_true_d", th_u, d_true),
                                    ("alg1_true_d", th_c, d_true)):
                    if d is None:
                        wrong[cell] += 1
                        continue
                    got = closest_shoe(np.array([e[0] + d * math.cos(th), e[1] + d * math.sin(th), h]), shoes)
                    if got != c:
                        wrong[cell] += 1
                        if cell in ("raw", "alg1"):
                            further.append(order.index(got) > order.index(c))
                try:
                    wrong["elevation"] += closest_shoe(cal_e.target(e, w, h)[2], shoes) != c
                except PerceptionError:
                    wrong["elevation"] += 1
                true_az = shoe_angle(e, shoes[c])
                err = math.degrees(math.remainder(th_u - true_az, 2 * math.pi))
                signed.append(err)
                az_raw.append(abs(err))
                az_c.append(abs(math.degrees(math.remainder(th_c - true_az, 2 * math.pi))))
                ratio.append(d_raw / d_true if d_raw is not None else math.inf)
    out = {cell: wrong[cell] / n for cell in CELLS}
    out.update(az_raw_deg=float(np.median(az_raw)), az_alg1_deg=float(np.median(az_c)),
               distance_ratio=float(np.median(ratio)), missed_plane=float(np.mean(np.isinf(ratio))),
               az_raw_signed_deg=float(np.median(signed)),
               wrong_further_along_row=float(np.mean(further)) if further else float("nan"))
    return out


def main(argv: list[str] | None = None) -> int:
    for arg in (argv if argv is not None else sys.argv[1:]):
        r = wrong_shoe_cells(int(arg))
        sys.stdout.write(f"{arg} " + " ".join(f"{k}={v:.3f}" for k, v in r.items()) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Seed 001 on the MuJoCo Baxter: teaching recorded from the simulated arms, perception in the rendered
depth, execution on both Baxter arms, the arm's own wrench estimate."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.core.rng import substream
from dressbot.garments.tshirt import GRAVITY_M_S2, body_tension
from dressbot.tasks.tshirt.execution import measure_workspace, run_trial, teaching_for
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.system import TShirtScenario, learn
from dressbot.tasks.tshirt.teach import teacher_path


def run_trial_sim(scenario, seed, skill):
    return run_trial(scenario, seed, skill, "sim")


@pytest.fixture(scope="module", params=["sim", "kinematic"])
def teaching(request):
    """The teaching run on each backend (the same task code)."""
    return teaching_for(TShirtScenario(), request.param)


@pytest.fixture(scope="module")
def sim_skill():
    return learn(teaching_for(TShirtScenario(), "sim").demo, TShirtScenario().dmp)


def test_world_teaching_dresses_the_mannequin(teaching):
    sc = TShirtScenario()
    m = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    for arm in ARMS:
        segs = m.arms[arm].segments
        need = segs[0].length_m + segs[1].length_m + sc.success_fraction * segs[2].length_m
        assert teaching.outcome[arm] == "on_arm"
        assert teaching.depth_m[arm] >= need
    assert teaching.tracking_error_m < 0.02  # the placement keeps the taught path in Baxter's workspace


def test_demonstration_is_recorded_from_the_arm_not_the_plan(teaching):
    """The reach is a joint-space move of the arm, so the recorded reach leaves the teacher's Cartesian
    line by far more than the 2 mm recording noise; during the clothing part it follows the path."""
    sc = TShirtScenario()
    p = sc.teacher
    m = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    rng = substream(sc.demo_seed, "teacher_path")
    demo = teaching.demo
    n_r = int(round(p.reach_s * p.rate_hz))
    for arm in ARMS:
        home = np.array(p.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])
        _, path, _ = teacher_path(m.arms[arm], p, home, rng)
        dev = np.linalg.norm(demo.p[arm] - path, axis=1)
        assert dev[:n_r].max() > 0.05
        assert np.median(dev[n_r:]) < 0.01
    q = demo.q["left"]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)


@pytest.mark.slow
def test_world_trial_at_the_taught_posture_succeeds(sim_skill):
    o = run_trial_sim(TShirtScenario(), 1, sim_skill)
    assert o.success, o.outcome
    assert o.tracking_error_m < 0.03
    assert o.landmark_error_m < 0.1 and o.calibration_rms_m < 0.02
    assert len(o.force_norm_n["left"]) == len(o.t_s) > 100


@pytest.mark.slow
def test_world_trial_is_deterministic_by_seed(sim_skill):
    sc = replace(TShirtScenario(), inclination_deg=5.0)
    a = run_trial_sim(sc, 4, sim_skill)
    b = run_trial_sim(sc, 4, sim_skill)
    assert a.outcome == b.outcome
    np.testing.assert_array_equal(a.force_norm_n["right"], b.force_norm_n["right"])
    c = run_trial_sim(sc, 5, sim_skill)
    assert not np.array_equal(a.force_norm_n["right"], c.force_norm_n["right"])


def test_default_placement_keeps_the_taught_path_in_baxters_workspace():
    """docs/tshirt.md "Placement": the clothing path is reachable and trackable within the sweep. (+15 deg, was
    +20 deg until the gripper was taught pitched 5 deg down (fifth session): on the +20 deg path the right arm
    then flips its wrist (75 cm, 107 deg off) before the left arm's contact stop at 42 % of the path; the
    MuJoCo sweep ends at +10 deg, docs/tshirt.md.)"""
    rows = measure_workspace(TShirtScenario(), (-15.0, 15.0))
    assert len(rows) == 4
    for r in rows:
        assert r["ik_max_error_m"] < 0.005, r
        if r["inclination_deg"] < 0:  # the whole path, tracked without meeting the mannequin
            assert r["safety_stop"] == "" and r["tracked_fraction"] == 1.0, r
        # with people colliding (issue 12) the empty arms meet the mannequin's forearms on the +15 deg path
        # (a 43 N stop about half way in, docs/tshirt.md); up to a stop the path is tracked, with
        # up to 5 mm more error and 1 deg more tilt in the last periods where the contact pushes the arm
        # before the stop trips (Baxter's estimate reads no joint friction, so it trips ~1 N later)
        limit_m, limit_deg = (0.01, 2.0) if r["safety_stop"] == "" else (0.015, 3.0)
        assert r["track_max_error_m"] < limit_m and r["track_max_tilt_deg"] < limit_deg, r


@pytest.mark.slow
def test_world_detector_stops_and_backs_off_on_the_wrench_estimate(sim_skill):
    """A caught armhole at -20 deg: the arm's own wrench estimate crosses the threshold, the arms stop
    and back off, and the garment force falls."""
    sc = replace(TShirtScenario(), inclination_deg=-20.0)
    seed = 79803  # a failure of the quick sweep (issue 12): right armhole missed, left caught until ~20 N
    free = run_trial_sim(sc, seed, sim_skill)
    assert not free.success and max(float(v.max()) for v in free.force_norm_n.values()) > 20.0
    o = run_trial_sim(replace(sc, detector_threshold_n=10.0), seed, sim_skill)
    assert o.detected_s is not None and not o.success
    k = int(np.searchsorted(o.t_s, o.detected_s))
    assert max(float(o.force_norm_n[a][k]) for a in ARMS) > 10.0  # the estimate, not the true force, tripped it
    peak_after = max(float(o.force_true_n[a][k:].max()) for a in ARMS)
    final = max(float(o.force_true_n[a][-1]) for a in ARMS)
    # backing off relieves the caught rim's stretch: what is left is the hanging shirt, i.e. the body's pull
    # between the grippers where they stopped plus half the weight (+ 1 N of residual stretch)
    p = TShirtScenario().garment
    body = body_tension(p, o.p_tip["left"][-1], o.p_tip["right"][-1]).tension_n
    hanging = float(np.hypot(body, 0.5 * p.mass_kg * GRAVITY_M_S2))
    assert final <= hanging + 1.0 and peak_after > hanging + 3.0, (final, hanging, peak_after)

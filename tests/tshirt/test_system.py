"""The seed 001 pipeline on the kinematic Baxter (the ablation backend, same task code as the MuJoCo one):
generalisation, determinism, success at the taught posture, stop and back off."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.garments.tshirt import GRAVITY_M_S2, body_tension
from dressbot.tasks.tshirt.execution import run_trial as _run_trial
from dressbot.tasks.tshirt.execution import skill_for
from dressbot.tasks.tshirt.system import TShirtScenario, generalise_start_goal

BACKEND = "kinematic"


def run_trial(scenario, seed, skill):
    return _run_trial(scenario, seed, skill, BACKEND)


@pytest.fixture(scope="module")
def skill():
    return skill_for(TShirtScenario(), BACKEND)


def test_learned_dmps_reproduce_the_taught_clothing_path(skill):
    for arm, dmp in skill.dmps.items():
        r = dmp.rollout(dt_s=0.01)
        assert np.linalg.norm(r.x[-1] - dmp.g_) < 0.01
        assert np.all(np.isfinite(r.x)), arm


def test_start_and_goal_move_with_the_landmarks(skill):
    moved = {a: {k: v + np.array([0.0, 0.0, 0.1]) for k, v in lm.items()} for a, lm in skill.landmarks.items()}
    x0, g = generalise_start_goal(skill, "left", moved)
    np.testing.assert_allclose(x0, skill.dmps["left"].x0_ + [0, 0, 0.1])
    np.testing.assert_allclose(g, skill.dmps["left"].g_ + [0, 0, 0.1])


def test_trial_is_deterministic_by_seed(skill):
    sc = TShirtScenario(inclination_deg=5.0)
    a = run_trial(sc, 7, skill)
    b = run_trial(sc, 7, skill)
    assert a.success == b.success and a.outcome == b.outcome
    np.testing.assert_array_equal(a.force_norm_n["left"], b.force_norm_n["left"])
    c = run_trial(sc, 8, skill)
    assert not np.array_equal(a.force_norm_n["left"], c.force_norm_n["left"])


def test_taught_posture_succeeds_with_small_forces(skill):
    o = run_trial(TShirtScenario(), 3, skill)
    assert o.success
    assert max(float(v.max()) for v in o.force_norm_n.values()) < 8.0
    assert o.landmark_error_m < 0.1 and o.calibration_rms_m < 0.02


def test_far_posture_fails(skill):
    o = run_trial(TShirtScenario(inclination_deg=35.0), 3, skill)
    assert not o.success
    assert o.failure_onset_s is not None


def test_detection_stops_and_backs_off(skill):
    # a force-visible failure (issue 12 mechanics: at +30 deg armholes caught far off the hand axis pull
    # past the pinch's hold force before the widened opening passes the fingertips), rerun with the detector
    base = TShirtScenario(inclination_deg=30.0)
    free = run_trial(base, 0, skill)
    assert not free.success and max(float(v.max()) for v in free.force_norm_n.values()) > 20.0
    seed = 0
    o = run_trial(replace(base, detector_threshold_n=10.0), seed, skill)
    assert o.detected_s is not None and not o.success
    assert any(e == "failure_detected" for _, e, _ in o.events)
    k = int(np.searchsorted(o.t_s, o.detected_s))
    peak_after = max(float(o.force_true_n[a][k:].max()) for a in o.force_true_n)
    final = max(float(o.force_true_n[a][-1]) for a in o.force_true_n)
    # backing off releases the stretched garment: what is left is at most the hanging shirt (the body's pull
    # between where the grippers stopped plus half the weight, + 1 N of residual stretch)
    p = base.garment
    body = body_tension(p, o.p_tip["left"][-1], o.p_tip["right"][-1]).tension_n
    hanging = float(np.hypot(body, 0.5 * p.mass_kg * GRAVITY_M_S2))
    assert final <= hanging + 1.0 and peak_after > hanging + 3.0, (final, hanging, peak_after)

"""T-shirt armhole mechanics: the failure modes of seed 001 Fig. 8 arise from geometry and friction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.garments.tshirt import ArmholeModel, TShirtParams, ring_frame
from dressbot.tasks.tshirt.mannequin import Mannequin

ARM = Mannequin(0.0).arms["left"]
A = ARM.segments[0].axis  # fingertips -> shoulder
TIP = ARM.segments[0].tip_array


def _run(params: TShirtParams, offset_z: float, drift_z: float = 0.0, approach=A, n: int = 800):
    """Move the grasp from in front of the fingertips to the shoulder; the ring centre is ``offset_z``
    above the limb axis at the start and ``offset_z + drift_z`` at the end."""
    model = ArmholeModel(params, ARM.segments)
    lift = np.array([0.0, 0.0, params.hang_m])
    start = TIP - 0.05 * A + lift + [0, 0, offset_z]
    goal = ARM.shoulder - 0.03 * A + lift + [0, 0, offset_z + drift_z]
    forces = []
    for i, u in enumerate(np.linspace(0.0, 1.0, n)):
        upd = model.update(i * 0.01, start + u * (goal - start), approach)
        forces.append(upd.force_on_gripper_n)
    return model, np.asarray(forces)


def test_ring_hangs_below_the_grasp():
    c, n = ring_frame([0, 0, 1.0], [1.0, 0, 0], 0.07)
    np.testing.assert_allclose(c, [0, 0, 0.93])
    np.testing.assert_allclose(n, [1.0, 0, 0])


def test_centred_path_dresses_the_arm_with_small_force():
    model, f = _run(TShirtParams(), 0.0)
    assert model.state.state == "on_arm"
    assert model.state.depth_m == pytest.approx(model.goal_depth_m)
    assert np.max(np.linalg.norm(f, axis=1)) < 3.0


def test_offset_between_clearance_and_rim_catches_on_the_fingers():
    p = TShirtParams()
    clear = p.armhole_radius_m - ARM.segments[0].radius_m + p.entry_compliance_m
    model, f = _run(p, clear + 0.02)
    kinds = [e for _, e in model.state.events]
    assert kinds[0] == "caught_on_fingers"
    norms = np.linalg.norm(f, axis=1)
    assert norms.max() > p.hold_force_n * 0.9  # the garment stretches while the robot moves on
    assert model.state.state == "dropped"


def test_large_offset_misses_the_arm_with_no_force_signature():
    p = TShirtParams()
    model, f = _run(p, p.armhole_radius_m + ARM.segments[0].radius_m + 0.01)
    assert model.state.state == "missed"
    assert np.max(np.linalg.norm(f, axis=1)) < 1.0  # only the garment's weight


def test_lateral_drift_along_the_arm_sticks_on_the_arm():
    p = replace(TShirtParams(), hold_force_n=1e3)  # keep it in the gripper to see the sticking
    model, f = _run(p, 0.0, drift_z=0.25)
    assert model.state.state == "on_arm"
    assert ARM.segments[0].length_m < model.state.depth_m < model.goal_depth_m - 0.05
    assert np.linalg.norm(f[-1]) > 10.0


def test_friction_raises_the_force_of_a_pressed_ring():
    peaks = []
    for mu in (0.3, 0.45, 0.6):
        _, f = _run(replace(TShirtParams(), friction_coefficient=mu, hold_force_n=1e3), 0.0, drift_z=0.06)
        peaks.append(np.max(np.linalg.norm(f, axis=1)))
    assert peaks[0] < peaks[1] < peaks[2]


def test_tilted_ring_has_less_clearance():
    p = TShirtParams()
    off = p.armhole_radius_m - ARM.segments[0].radius_m + p.entry_compliance_m - 0.005
    ok, _ = _run(p, off)
    assert ok.state.events[0][1] == "entered"
    tilt = np.array([np.cos(0.6), 0.0, np.sin(0.6)])
    bad, _ = _run(p, off, approach=tilt)
    assert bad.state.events[0][1] == "caught_on_fingers"


def test_force_opposes_the_pull():
    p = replace(TShirtParams(), hold_force_n=1e3)
    _, f = _run(p, 0.0, drift_z=0.25)
    assert f[-1] @ A < 0  # the garment pulls the gripper back towards the fingertips


def test_regression_first_update_beyond_the_fingertips_is_not_a_miss():
    """A ring first seen beyond the fingertip plane, far beside the hand (reaching from home), must not
    count as missing the arm; it can still enter when brought in front of the fingertips."""
    p = TShirtParams()
    model = ArmholeModel(p, ARM.segments)
    lift = np.array([0.0, 0.0, p.hang_m])
    model.update(0.0, TIP + 0.05 * A + lift + [0.0, 0.3, 0.0], A)
    assert model.state.state == "approach"
    model.update(0.01, TIP - 0.03 * A + lift, A)
    model.update(0.02, TIP + 0.02 * A + lift, A)
    assert model.state.state == "on_arm"

"""T-shirt armhole mechanics: the failure modes of seed 001 Fig. 8 arise from geometry and friction."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.garments.tshirt import ArmholeModel, TShirtGarment, TShirtParams, body_tension, ring_frame
from dressbot.sim import GripperState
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


def test_caught_rim_slips_into_the_opening_when_the_pull_has_widened_it():
    """A rim caught 2 cm beyond the clearance: the fabric stretches while the robot moves on, its pull widens
    the knit opening by F / k_rim, and the rim slips over the fingertips when the widening reaches 2 cm,
    i.e. at F = k_rim * 0.02 (issue 12: the force peak comes from the mechanics, not the grip)."""
    p = TShirtParams()
    clear = p.armhole_radius_m - ARM.segments[0].radius_m + p.entry_compliance_m
    model, f = _run(p, clear + 0.02)
    kinds = [e for _, e in model.state.events]
    assert kinds[:2] == ["caught_on_fingers", "freed_from_fingers"]
    norms = np.linalg.norm(f, axis=1)
    k_free = next(i for i, x in enumerate(norms) if x < norms.max() and i > int(np.argmax(norms)))
    pull_at_release = p.rim_stretch_stiffness_n_per_m * 0.02
    weight = 0.5 * p.mass_kg * 9.81
    # the largest pull is the step before the release: within one step of travel (~1.1 mm * k_a) of it
    step_n = p.axial_stiffness_n_per_m * np.linalg.norm(ARM.shoulder - TIP) / 800
    assert np.hypot(pull_at_release, weight) - step_n - 0.05 <= norms.max() <= np.hypot(pull_at_release, weight) + 0.05
    assert k_free > 0 and model.state.state != "dropped"


def test_caught_rim_slips_out_of_the_gripper_only_above_the_hold_force():
    """The same catch with a pinch that holds less than the release pull (10 N): the garment slips out."""
    p = replace(TShirtParams(), hold_force_n=8.0)
    clear = p.armhole_radius_m - ARM.segments[0].radius_m + p.entry_compliance_m
    model, f = _run(p, clear + 0.02)
    assert [e for _, e in model.state.events] == ["caught_on_fingers", "garment_slipped_from_gripper"]
    assert np.linalg.norm(f, axis=1).max() <= 8.0 + 0.2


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
    # a ring held at its top edge (hang ~ r): with a longer hang the tilted ring's centre swings away from
    # the hand before it reaches the fingertips and never meets them (another test's business)
    p = TShirtParams(hang_m=0.07)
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


def test_body_tension_is_zero_when_slack_and_k_times_stretch_when_taut():
    p = TShirtParams()
    slack = body_tension(p, [0.0, 0.2, 0.0], [0.0, -0.2, 0.0])
    assert slack.tension_n == 0.0 and np.all(slack.pull_on_left_n == 0.0)
    sag = np.sqrt(0.25 * p.body_rest_width_m**2 - 0.2**2)
    np.testing.assert_allclose(slack.neck_point_m, [0.0, 0.0, -sag])
    taut = body_tension(p, [0.0, 0.4, 0.0], [0.0, -0.4, 0.0])
    T = p.body_stiffness_n_per_m * (0.8 - p.body_rest_width_m)
    assert taut.tension_n == pytest.approx(T)
    np.testing.assert_allclose(taut.pull_on_left_n, [0.0, -T, 0.0])
    np.testing.assert_allclose(taut.neck_point_m, [0.0, 0.0, 0.0])


def test_the_other_arm_decides_whether_an_armhole_enters():
    """The left ring 7 cm off the hand axis (beyond the 5.8 cm clearance) on the outer side catches on the
    fingers when the shirt body is slack; with the right grasp far away the taut body pulls the ring inwards
    (pull / k_lat) and it enters: the two arms interact through the shirt."""
    p = TShirtParams()
    chains = {a: Mannequin(0.0).arms[a].segments for a in ("left", "right")}
    outward = np.cross([0.0, 0.0, 1.0], A)  # in the ring plane, away from the right arm (+y side)
    outward /= np.linalg.norm(outward)
    lift = np.array([0.0, 0.0, p.hang_m])
    R = np.column_stack([np.cross([0.0, 1.0, 0.0], A) / np.linalg.norm(np.cross([0.0, 1.0, 0.0], A)), np.zeros(3), A])
    R[:, 1] = np.cross(R[:, 2], R[:, 0])
    first = {}
    for right_y in (0.05, -0.6):  # slack body / taut body
        garment = TShirtGarment(p, chains)
        for i, u in enumerate(np.linspace(0.0, 1.0, 200)):
            left = TIP - 0.05 * A + u * 0.25 * A + lift + 0.07 * outward
            right = np.array([0.3, right_y, left[2]]) if right_y < 0 else left + [0.0, -0.3, 0.0] - 0.2 * A
            garment.advance(i * 0.01, 0.01, {"left": GripperState(left, R, np.zeros(3), True),
                                             "right": GripperState(right, R, np.zeros(3), True)})
        first[right_y] = garment.armholes["left"].state.events[0][1]
        tension = garment.body.tension_n if garment.body is not None else 0.0
        assert (tension > 2.0) == (right_y < 0)
    assert first == {0.05: "caught_on_fingers", -0.6: "entered"}

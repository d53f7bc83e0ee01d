"""The T-shirt as a world-stepped garment (``TShirtGarment``): the same mechanics as a direct
``ArmholeModel.update``, held only by closed grippers, forces that reach the grippers and the wrench
estimate on both robot backends."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.core.rng import substream
from dressbot.core.transforms import rot_z
from dressbot.garments.tshirt import GRAVITY_M_S2, ArmholeModel, TShirtGarment, TShirtParams, sample_tshirt_params
from dressbot.sim import GraspStatus, GripperState
from dressbot.tasks.tshirt.execution import hand_over_tshirt, home_position
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.scene import open_setup
from dressbot.tasks.tshirt.system import TShirtScenario

ARM = Mannequin(0.0).arms["left"]
A = ARM.segments[0].axis
TIP = ARM.segments[0].tip_array


def _approach_path(params: TShirtParams, offset_z: float, n: int = 400) -> np.ndarray:
    lift = np.array([0.0, 0.0, params.hang_m])
    start = TIP - 0.05 * A + lift + [0, 0, offset_z]
    goal = ARM.shoulder - 0.03 * A + lift + [0, 0, offset_z]
    return start + np.linspace(0.0, 1.0, n)[:, None] * (goal - start)


def _R_with_z(z: np.ndarray) -> np.ndarray:
    z = z / np.linalg.norm(z)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@pytest.mark.parametrize(("offset_z", "hold_n", "expected", "first"), [
    (0.0, 30.0, "on_arm", "entered"),  # dressed
    (0.07, 30.0, "on_arm", "caught_on_fingers"),  # caught, then slips over the fingertips into the opening
    (0.07, 4.0, "dropped", "caught_on_fingers"),  # caught, slips out of a weak pinch before the ~6 N release
])
def test_world_stepped_garment_runs_the_same_mechanics_as_a_direct_update(offset_z, hold_n, expected, first):
    """Gripper states in a world frame rotated and shifted from the chains' frame give the same armhole
    states and (rotated) forces as calling ArmholeModel.update with the chain-frame poses."""
    p = TShirtParams(hold_force_n=hold_n)
    R_wf, p_wf = rot_z(0.4), np.array([0.3, -0.2, 0.93])
    garment = TShirtGarment(p, {"left": ARM.segments}, p_wf, R_wf)
    direct = ArmholeModel(p, ARM.segments)
    R_grip = _R_with_z(A)
    for i, x in enumerate(_approach_path(p, offset_z)):
        g = GripperState(p_wf + R_wf @ x, R_wf @ R_grip, np.zeros(3), True)
        f = garment.advance(i * 0.01, 0.01, {"left": g})["left"]
        ref = direct.update(i * 0.01, x, R_grip[:, 2]).force_on_gripper_n
        np.testing.assert_allclose(f, R_wf @ ref, atol=1e-12)
    assert garment.armholes["left"].state.events == direct.state.events
    assert garment.armholes["left"].state.depth_m == pytest.approx(direct.state.depth_m, abs=1e-12)
    assert garment.armholes["left"].state.events[0][1] == first
    assert garment.armholes["left"].state.state == expected
    assert garment.holds("left") == (expected != "dropped")


def test_armhole_is_held_only_by_a_closed_gripper_and_falls_when_it_opens():
    p = TShirtParams()
    garment = TShirtGarment(p, {"left": ARM.segments})
    R = _R_with_z(A)
    x = TIP - 0.3 * A
    open_state = GripperState(x, R, np.zeros(3), False)
    assert np.all(garment.advance(0.0, 0.0, {"left": open_state})["left"] == 0.0)
    assert not garment.holds("left") and garment.armholes["left"].state.events == []
    closed = open_state._replace(closed=True)
    f = garment.advance(0.01, 0.01, {"left": closed})["left"]
    np.testing.assert_allclose(f, [0.0, 0.0, -0.5 * p.mass_kg * GRAVITY_M_S2])  # half the shirt hangs on it
    assert garment.holds("left")
    assert np.all(garment.advance(0.02, 0.01, {"left": open_state})["left"] == 0.0)
    assert garment.armholes["left"].state.state == "dropped"
    assert garment.armholes["left"].state.events[-1] == (0.02, "released_by_gripper")
    assert np.all(garment.advance(0.03, 0.01, {"left": closed})["left"] == 0.0)  # it fell: nothing to hold
    assert not garment.holds("left")


@pytest.mark.parametrize("backend", ["sim", "kinematic"])
def test_registered_tshirt_pulls_the_grippers_and_the_wrench_estimate_sees_it(backend):
    """Handed over at home, both armholes hang from the closed grippers: grasp status HOLDING, the true
    force is half the shirt's weight, downwards, plus the shirt body's pull towards the other gripper (the
    grippers are 0.6 m apart, the body 0.5 m: taut), and the estimate (environment on the gripper) reads
    F_z < 0."""
    sc = TShirtScenario()
    setup = open_setup(backend, sc, 0.0, 3)
    robot = setup.robot
    try:
        def hold() -> dict[str, float]:
            fz: dict[str, list[float]] = {a: [] for a in ARMS}
            for _ in range(60):
                for a in ARMS:
                    robot.arm(a).command_joint_velocities(np.zeros(7))
                robot.step()
                for a in ARMS:
                    fz[a].append(float(robot.arm(a).estimated_wrench()[2]))
            return {a: float(np.median(fz[a][20:])) for a in ARMS}

        # the sensed estimate of an arm at rest reads its gravity-model error: the shirt's weight is the
        # change from the estimate before the hand-over (as on a robot tared at rest)
        offset = hold()
        params = sample_tshirt_params(sc.garment, substream(3, "garment"))
        assert 2 * abs(home_position(sc, "left")[1]) > params.body_rest_width_m  # the body is taut at home
        garment = hand_over_tshirt(robot, params, Mannequin(0.0, sc.mannequin))
        weight = 0.5 * params.mass_kg * GRAVITY_M_S2
        loaded = hold()
        assert garment.body is not None and garment.body.tension_n > 1.0
        for a in ARMS:
            assert robot.arm(a).grasp_status() == GraspStatus.HOLDING
            pull = garment.body.pull_on_left_n * (1.0 if a == "left" else -1.0)
            R = np.asarray(robot.base_pose().R)
            np.testing.assert_allclose(robot.sim.true_external_force(a), [0.0, 0.0, -weight] + R @ pull, atol=1e-12)
            # joint-torque noise through the median filter, on a difference of two medians (the body's pull
            # is horizontal at home: both grippers at the same height)
            assert loaded[a] - offset[a] == pytest.approx(-weight, abs=0.4)
            assert garment.armholes[a].state.state == "approach"
    finally:
        robot.close()

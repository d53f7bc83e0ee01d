"""The flex T-shirt as a world-stepped garment (small meshes, scripted grippers, no robot): pinching, the
armhole state read from the cloth, slipping, releasing, divergence; and the glove and the shirt sharing one
stepping loop."""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np
import pytest

from dressbot.core.errors import InputError, SimulationDiverged
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.flex.coupling import PinchedCloth
from dressbot.garments.flex.glove import FlexGloveCoupling
from dressbot.garments.flex.shirt import FlexShirtSpec, FlexTShirtCoupling, ShirtCloth
from dressbot.garments.flex.sleeve import JERSEY
from dressbot.garments.tshirt import TShirtParams

#: a straight horizontal arm along +x, fingertips at the origin (seed 001 mannequin's radii and lengths)
ARM = (BodyCapsule("hand", (0.16, 0.0, 0.0), (0.0, 0.0, 0.0), 0.027),
       BodyCapsule("forearm", (0.38, 0.0, 0.0), (0.16, 0.0, 0.0), 0.035),
       BodyCapsule("upper_arm", (0.66, 0.0, 0.0), (0.38, 0.0, 0.0), 0.043))
#: the gripper's approach axis along the arm (+x): its frame's z column
R_APPROACH = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
SMALL = FlexShirtSpec(n_around=8, n_along=3)
DT_S = 0.01


class Grip(NamedTuple):
    p_world_m: np.ndarray
    R_world: np.ndarray
    closed: bool


def _pull(coupling: FlexTShirtCoupling, start_x: float, end_x: float, speed_m_s: float = 0.4,
          open_at_x: float | None = None) -> list[np.ndarray]:
    """Carry the grasp point (``hang`` above the arm's axis) from ``start_x`` to ``end_x`` along the arm, the
    gripper closed from the start (opened past ``open_at_x``); the forces on the gripper per step."""
    hang = coupling.params.hang_m
    n = int(round((end_x - start_x) / speed_m_s / DT_S))
    forces = []
    for k in range(n + 1):
        x = start_x + (end_x - start_x) * k / n
        closed = open_at_x is None or x < open_at_x
        f = coupling.advance(k * DT_S, DT_S if k else 0.0, {"left": Grip(np.array([x, 0.0, hang]), R_APPROACH,
                                                                         closed)})
        forces.append(f["left"])
    return forces


def test_the_glove_and_the_shirt_step_through_one_shared_loop() -> None:
    assert issubclass(FlexGloveCoupling, PinchedCloth) and issubclass(ShirtCloth, PinchedCloth)


def test_a_sleeve_pulled_along_the_arm_goes_on_and_reads_its_depth_from_the_cloth() -> None:
    p = TShirtParams()
    shirt = FlexTShirtCoupling(p, {"left": ARM}, spec=SMALL)
    assert shirt.cloth is None and not shirt.holds("left")
    forces = _pull(shirt, -0.05, 0.45)
    hole = shirt.armholes["left"].state
    assert shirt.holds("left") and shirt.cloth is not None
    assert shirt.events[0][1] == "garment_grasp" and "2 armhole vertices" in shirt.events[0][2]
    assert hole.state == "on_arm" and [e for _, e in hole.events][0] == "entered"
    # the free rim is on the upper arm, past the elbow (0.38 m), within the stuck lag of the grippers' ring
    # centre (0.45 m deep; the hanging rim swings a little ahead of it as the grippers stop)
    assert 0.38 < hole.depth_m < 0.45 + SMALL.stuck_lag_m and hole.segment == 2 and hole.stuck_since_s is None
    # the gripper carries the sleeve and half the shirt's weight (0.59 N), a little more while it drags
    fz = np.array([f[2] for f in forces[10:]])
    assert np.all(fz < 0) and 0.5 < -np.median(fz) < 1.5
    assert shirt.diverged == "" and shirt.n_vertices == 8 * 3 and shirt.real_time_factor > 0


def test_a_gripper_that_opens_lets_the_armhole_fall() -> None:
    shirt = FlexTShirtCoupling(TShirtParams(), {"left": ARM}, spec=SMALL)
    forces = _pull(shirt, -0.05, 0.2, open_at_x=0.1)
    assert not shirt.holds("left") and np.allclose(forces[-1], 0.0)
    assert shirt.armholes["left"].state.state == "dropped"
    assert shirt.armholes["left"].state.events[-1][1] == "released_by_gripper"


def test_the_pinch_slips_when_the_sustained_pull_exceeds_the_hold_force() -> None:
    # a pinch that holds less than half the shirt's weight (0.59 N) lets go within SLIP_WINDOW steps of the
    # armhole meeting the arm (as the reduced-order ring, not while it is carried in the air)
    shirt = FlexTShirtCoupling(replace(TShirtParams(), hold_force_n=0.3), {"left": ARM}, spec=SMALL)
    _pull(shirt, -0.05, 0.2)
    st = shirt.armholes["left"].state
    assert [e for _, e in st.events] == ["entered", "garment_slipped_from_gripper"] and st.state == "dropped"
    assert not shirt.holds("left")


def test_an_unstable_fabric_ends_as_diverged_and_stays_so() -> None:
    # edges ten times softer than jersey's stretch beyond 3x under the sleeve's weight (docs/cloth.md)
    soft = replace(JERSEY, edge_timeconst_s=0.2)
    shirt = FlexTShirtCoupling(TShirtParams(), {"left": ARM}, spec=SMALL, material=soft)
    with pytest.raises(SimulationDiverged, match="flex T-shirt"):
        _pull(shirt, -0.05, 0.45)
    assert "stretched" in shirt.diverged
    with pytest.raises(SimulationDiverged):
        _pull(shirt, 0.0, 0.01)


def test_bad_input_is_a_clear_error() -> None:
    with pytest.raises(InputError, match="stuck_lag_m"):
        FlexShirtSpec(stuck_lag_m=0.0)
    with pytest.raises(InputError, match="chain"):
        FlexTShirtCoupling(TShirtParams(), {})
    shirt = FlexTShirtCoupling(TShirtParams(), {"left": ARM, "right": ARM}, spec=SMALL)
    with pytest.raises(InputError, match="right"):
        shirt.advance(0.0, 0.0, {"left": Grip(np.zeros(3), R_APPROACH, True)})


def test_an_armhole_carried_beside_the_hand_misses_the_arm() -> None:
    shirt = FlexTShirtCoupling(TShirtParams(), {"left": ARM}, spec=SMALL)
    hang = shirt.params.hang_m
    for k in range(60):  # 0.15 m beside the arm's axis, past the wrist (0.16 m)
        x = -0.05 + 0.3 * k / 59
        shirt.advance(k * DT_S, DT_S if k else 0.0, {"left": Grip(np.array([x, 0.15, hang]), R_APPROACH, True)})
    st = shirt.armholes["left"].state
    assert st.state == "missed" and [e for _, e in st.events] == ["missed_arm"]


def test_a_sampled_hang_just_below_the_radius_still_grasps_two_vertices() -> None:
    from dressbot.garments.flex.shirt import trial_sleeve

    spec = FlexShirtSpec()
    # acos(0.074 / 0.076) = 13 deg: nearer the top than half the 30-deg vertex spacing
    s = trial_sleeve(replace(TShirtParams(), armhole_radius_m=0.076, hang_m=0.074), spec)
    assert list(s.grasp_vertices()) == [2, 4]
    # further below the top, the grasp follows the rim where it is hang above the centre (acos(0.04/0.075) = 58)
    s = trial_sleeve(replace(TShirtParams(), hang_m=0.04), spec)
    assert list(s.grasp_vertices()) == [1, 5]
    assert trial_sleeve(TShirtParams(), spec).grasp_angle == 30.0  # the shirt's strap: beside the top

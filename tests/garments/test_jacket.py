"""The jacket as a world-stepped garment: entry rules on the user's moves, the unchanged armhole mechanics,
forces reaching the gripper's wrench estimate, and the robot's force-limit stop."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.resolved_rate import joint_velocities_for_twist
from dressbot.control.safety import SafetyConfig
from dressbot.core.errors import InputError, SafetyStop
from dressbot.core.geometry import BodyCapsule
from dressbot.garments.jacket import (
    ARMHOLE_POINT_ON_UPPER_ARM,
    ArmholeState,
    JacketGarment,
    JacketParams,
    advance_armhole,
    armhole_centre,
)
from dressbot.garments.tube import slide_opening
from dressbot.sim import GarmentCoupling, GraspStatus, GripperState, KinematicRobot

HAND_RADIUS_M = 0.04


class StraightArms:
    """Two straight arms along -x from shoulders at x = 0 (hand, forearm, upper arm), world frame."""

    def __init__(self, offset=(0.0, 0.0, 0.0)):
        self.offset = np.asarray(offset, dtype=float)
        self.versions = {"left": 0, "right": 0}

    def arm_chain(self, side):
        y = 0.2 if side == "left" else -0.2
        o = self.offset + [0.0, y, 0.0]

        def cap(name, a, b, r):
            return BodyCapsule(name, tuple(o + [a, 0, 0]), tuple(o + [b, 0, 0]), r)

        # base proximal, tip distal: upper arm 0 -> 0.3, forearm 0.3 -> 0.55, hand 0.55 -> 0.73 (along +x)
        return [cap("hand", 0.55, 0.73, HAND_RADIUS_M), cap("forearm", 0.3, 0.55, 0.045),
                cap("upper_arm", 0.0, 0.3, 0.05)]

    def pose_version(self, side):
        return self.versions[side]

    def move(self, side, offset):
        self.offset = np.asarray(offset, dtype=float)
        self.versions[side] += 1


def _grippers(p_right, p_left=(0.0, 0.5, 0.5), closed=True):
    def g(p):
        return GripperState(np.asarray(p, dtype=float), np.eye(3), np.zeros(3), closed)
    return {"left": g(p_left), "right": g(p_right)}


def _hand_centre(arms, side="right"):
    hand = arms.arm_chain(side)[0]
    return 0.5 * (hand.base_array + hand.tip_array)


def test_is_a_garment_coupling():
    assert isinstance(JacketGarment(JacketParams(), StraightArms()), GarmentCoupling)


@pytest.mark.parametrize("inside", [True, False])
def test_hand_enters_only_when_the_user_moves_within_the_clearance(inside):
    p = JacketParams()
    arms = StraightArms()
    g = JacketGarment(p, arms)
    clearance = p.armhole_radius_m - HAND_RADIUS_M
    ring = _hand_centre(arms) + [0.0, 0.0, (0.9 if inside else 1.1) * clearance]
    grip = ring + [0.0, 0.0, p.armhole_drop_m]
    g.advance(0.0, 0.0, _grippers(grip))
    assert not g.armhole_on_arm("right")  # the ring is at the hand, but the user has not moved into it
    arms.move("right", (0.0, 0.0, 0.0))  # the user reaches (here: stays where the ring already is)
    assert g.armhole_on_arm("right") is inside
    if inside:
        assert g.right.segment == 0 and g.right.depth_m == pytest.approx(0.5 * 0.18)
    assert np.allclose(g.ring_centre("right"), ring)


def test_forces_are_the_armhole_mechanics_and_act_only_on_the_right_gripper():
    p = JacketParams(friction_coefficient=0.4)
    arms = StraightArms()
    g = JacketGarment(p, arms)
    ring0 = _hand_centre(arms)
    g.advance(0.0, 0.0, _grippers(ring0 + [0, 0, p.armhole_drop_m]))
    arms.move("right", (0.0, 0.0, 0.0))
    ref = ArmholeState(segment=0, depth_m=0.5 * arms.arm_chain("right")[0].length_m)
    for k in range(60):  # pull the ring along the arm towards the shoulder (-x), slightly off axis
        grip = ring0 + [-0.01 * k, 0.0, p.armhole_drop_m + 0.002 * k]
        forces = g.advance(0.02 * k, 0.02, _grippers(grip))
        r = advance_armhole(ref, arms.arm_chain("right"), armhole_centre(grip, p), p)
        expect = np.zeros(3) if r is None else r.force_on_gripper_n
        np.testing.assert_array_equal(forces["right"], expect)
        np.testing.assert_array_equal(forces["left"], np.zeros(3))
        assert (g.right.segment, g.right.depth_m, g.right.done) == (ref.segment, ref.depth_m, ref.done)
    assert g.right.segment >= 1  # it slid past the hand


def test_open_gripper_holds_nothing_and_pulls_nothing():
    p = JacketParams()
    arms = StraightArms()
    g = JacketGarment(p, arms)
    ring = _hand_centre(arms)
    g.advance(0.0, 0.0, _grippers(ring + [0, 0, p.armhole_drop_m], closed=False))
    arms.move("right", (0.0, 0.0, 0.0))
    assert not g.holds("right") and not g.armhole_on_arm("right")
    f = g.advance(0.02, 0.02, _grippers(ring + [-0.2, 0, p.armhole_drop_m], closed=False))
    assert not f["right"].any()


def test_left_arm_in_when_its_armhole_point_is_within_the_radius():
    p = JacketParams()
    arms = StraightArms()
    g = JacketGarment(p, arms)
    up = arms.arm_chain("left")[2]
    point = up.base_array + ARMHOLE_POINT_ON_UPPER_ARM * (up.tip_array - up.base_array)
    for dz, expect in ((0.9 * p.armhole_radius_m, True), (1.1 * p.armhole_radius_m, False)):
        ring = point + [0.0, 0.0, dz]
        g.advance(0.0, 0.0, _grippers((0.6, -0.2, 0.5), p_left=ring + [0, 0, p.armhole_drop_m]))
        arms.move("left", (0.0, 0.0, 0.0))
        assert g.armhole_on_arm("left") is expect


def test_ring_before_registration_is_an_error():
    with pytest.raises(InputError, match="add_garment"):
        JacketGarment(JacketParams(), StraightArms()).ring_centre("right")


def test_force_reaches_the_wrench_estimate_and_the_force_limit_stops_the_robot():
    """On a robot: a sticking armhole (20 N of drag) pulled along the arm; the estimated wrench follows the
    garment's force (environment on the gripper), and the safety monitor stops the arm above 15 N."""
    robot = KinematicRobot("baxter", base_pos=(0.0, 0.0, 0.93), control_period_s=0.02,
                           safety=SafetyConfig(force_limit_n=15.0), seed=0)
    arm = robot.arm("right")
    robot.sim.teleport("right", (0.3, 0.6, 0.0, 1.2, 0.0, 0.6, 0.0))
    p = JacketParams(friction_coefficient=2.0, weight_drag_n=20.0)
    tip = arm.tip_pose().p
    ring = armhole_centre(tip, p)
    arms = StraightArms(offset=ring - [0.64, -0.2, 0.0])  # the right hand's centre at the ring
    g = JacketGarment(p, arms)
    arm.close_gripper()
    robot.sim.add_garment(g)
    assert arm.grasp_status() is GraspStatus.HOLDING
    arms.move("right", arms.offset)
    assert g.armhole_on_arm("right")
    with pytest.raises(SafetyStop) as stop:
        for _ in range(400):  # pull towards the shoulder (-x) at 5 cm/s
            arm.command_joint_velocities(joint_velocities_for_twist(arm.jacobian(), [-0.05, 0, 0, 0, 0, 0]))
            robot.step()
            true_f = robot.sim.true_external_force("right")
            np.testing.assert_array_equal(true_f, g.last_force_n)
            if np.linalg.norm(true_f) > 5.0:  # the estimate tracks the force within its noise (one step late)
                assert arm.estimated_wrench()[0] > 0.0  # the garment pulls the gripper back (+x)
    assert stop.value.reason == "force_limit"
    assert np.linalg.norm(arm.estimated_wrench()[:3]) > 15.0
    assert g.right.peak_force_n > 12.0


def test_the_armhole_carries_on_past_a_joint_in_one_update():
    """A gripper that passes the elbow within one update takes the ring onto the upper arm with it: the
    force is the upper arm's resistance at zero contact (the jacket's weight drag), not the stretch of a
    ring held at the forearm's base (300 N/m x 5 cm = 15 N, which stopped dressed trials)."""
    p = JacketParams()
    chain = StraightArms().arm_chain("right")
    forearm, upper = chain[1], chain[2]
    st = ArmholeState(segment=1, depth_m=forearm.length_m - 0.001)
    grip = np.array([0.25, -0.2, 0.0])  # on the upper arm's axis, 5 cm past the elbow (x = 0.3)
    held_at_joint = slide_opening(p.tube, forearm, st.depth_m, grip, extra_resistance_n=p.weight_drag_n)
    assert np.linalg.norm(held_at_joint.force_on_gripper_n) == pytest.approx(p.axial_stiffness_n_per_m * 0.05,
                                                                              rel=1e-9)
    res = advance_armhole(st, chain, grip, p)
    assert st.segment == 2 and not st.done and not st.caught
    # on the upper arm at zero contact the fit presses nothing: only the weight drag resists
    assert st.depth_m == pytest.approx(0.05 - p.weight_drag_n / p.axial_stiffness_n_per_m, abs=1e-12)
    assert np.linalg.norm(res.force_on_gripper_n) == pytest.approx(p.weight_drag_n, rel=1e-9)
    assert upper.length_m > st.depth_m > 0.0



def test_the_armhole_leaves_the_chain_over_the_shoulder_with_the_friction_it_slid_against():
    """The update in which the ring reaches the shoulder: the gripper feels the sliding friction, not the
    stretch to a projection 8 cm beyond the shoulder (300 N/m x 8 cm = 24 N, once, then nothing)."""
    p = JacketParams()
    chain = StraightArms().arm_chain("right")
    upper = chain[2]
    st = ArmholeState(segment=2, depth_m=upper.length_m - 0.01)
    grip = np.array([-0.08, -0.2, 0.0])  # on the upper arm's axis, 8 cm beyond the shoulder (x = 0)
    plain = slide_opening(p.tube, upper, st.depth_m, grip, extra_resistance_n=p.weight_drag_n)
    assert np.linalg.norm(plain.force_on_gripper_n) > 20.0
    res = advance_armhole(st, chain, grip, p)
    assert st.done and not st.caught
    np.testing.assert_allclose(res.force_on_gripper_n, -plain.required_force_n * upper.axis, atol=1e-12)
    assert plain.required_force_n < p.caught_force_n
    assert advance_armhole(st, chain, grip, p) is None  # off the chain from then on

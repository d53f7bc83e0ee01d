"""Weighted resolved-rate control (seed 000 eq. (1) with row weights): exponential decay of the error on a
robot-protocol arm, weights that change nothing where the arm can realise the twist and decide what is
given up where it cannot, speed caps, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.resolved_rate import pose_error
from dressbot.control.weighted_resolved_rate import PoseTarget, TipState, WeightedResolvedRate
from dressbot.core.errors import InputError
from dressbot.core.transforms import matrix_from_rpy
from dressbot.sim import KinematicRobot

#: a bent configuration of Baxter's left arm, away from singularities
BENT_RAD = np.array([0.17, -0.23, 0.15, 1.88, 0.15, 0.81, 0.0])
T_SHIRT = WeightedResolvedRate(gain_per_s=(5.0, 5.0, 5.0, 3.0, 3.0, 3.0), weights=(1.0, 1.0, 1.0, 0.5, 0.5, 0.5))


def _arm():
    robot = KinematicRobot("baxter", seed=0)
    robot.sim.teleport("left", BENT_RAD)
    return robot, robot.arm("left")


@pytest.mark.parametrize("controller", [T_SHIRT, WeightedResolvedRate(gain_per_s=(5.0, 5.0, 5.0, 3.0, 3.0, 3.0))],
                         ids=["weighted", "unweighted"])
def test_error_decays_exponentially_at_the_gains(controller):
    """On an ideal velocity-integrating arm, e_k+1 = (1 - K dt) e_k to first order: after t = 0.2 s the
    position error is exp(-5 t) and the rotation error exp(-3 t) of the start, whatever the weights."""
    robot, arm = _arm()
    pose = arm.tip_pose()
    target = PoseTarget(pose.p + np.array([0.01, -0.008, 0.006]), pose.R @ matrix_from_rpy([0.02, -0.015, 0.01]))
    e0 = pose_error(target.p_world_m, target.R_world, pose.p, pose.R)
    dt = robot.control_period_s
    n = 20
    for _ in range(n):
        arm.command_joint_velocities(controller.command(TipState.from_arm(arm), target))
        robot.step()
    pose = arm.tip_pose()
    e = pose_error(target.p_world_m, target.R_world, pose.p, pose.R)
    for rows, k in ((slice(0, 3), 5.0), (slice(3, 6), 3.0)):
        ratio = float(np.linalg.norm(e[rows]) / np.linalg.norm(e0[rows]))
        assert ratio == pytest.approx((1.0 - k * dt) ** n, rel=0.03)  # the discrete rate, up to 2nd-order terms
        assert ratio == pytest.approx(np.exp(-k * n * dt), rel=0.06)  # e0 exp(-K t)
        np.testing.assert_allclose(e[rows] / np.linalg.norm(e[rows]), e0[rows] / np.linalg.norm(e0[rows]), atol=0.02)


def test_weights_change_nothing_where_the_arm_realises_the_twist():
    """Full row rank (7-joint arm, well conditioned): {qd: W J qd = W v} = {qd: J qd = v}, and the
    minimum-norm solution is the same."""
    _, arm = _arm()
    state = TipState.from_arm(arm)
    target = PoseTarget(state.p_world_m + [0.02, 0.0, -0.01], state.R_world @ matrix_from_rpy([0.05, 0.0, 0.0]),
                        np.array([0.01, 0.02, 0.0]))
    plain = WeightedResolvedRate(gain_per_s=T_SHIRT.gain_per_s)
    np.testing.assert_allclose(T_SHIRT.command(state, target), plain.command(state, target), atol=1e-9)
    np.testing.assert_allclose(state.jacobian @ T_SHIRT.command(state, target), T_SHIRT.twist(state, target),
                               atol=1e-9)


def test_weights_decide_what_an_under_actuated_arm_gives_up():
    """With three joints for a six-row task the controller solves the weighted (damped) least squares
    min |W (J qd - v)|: down-weighting the orientation rows buys position accuracy, and the reverse."""
    rng = np.random.default_rng(4)
    J = rng.normal(size=(6, 3))
    state = TipState(np.zeros(3), np.eye(3), J)
    target = PoseTarget(np.array([0.05, -0.02, 0.03]), matrix_from_rpy([0.2, -0.1, 0.3]))
    residual = {}
    for w in (0.05, 0.5, 1.0, 5.0):
        ctl = WeightedResolvedRate(gain_per_s=2.0, weights=(1.0, 1.0, 1.0, w, w, w), damping=1e-4)
        v = ctl.twist(state, target)
        qd = ctl.command(state, target)
        W = np.array([1.0, 1.0, 1.0, w, w, w])
        ref = np.linalg.lstsq(W[:, None] * J, W * v, rcond=None)[0]
        np.testing.assert_allclose(qd, ref, rtol=1e-5, atol=1e-8)
        r = J @ qd - v
        residual[w] = (float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:])))
    ws = sorted(residual)
    pos = [residual[w][0] for w in ws]
    rot = [residual[w][1] for w in ws]
    assert pos == sorted(pos) and rot == sorted(rot, reverse=True)
    assert pos[0] < 0.02 * pos[-1]


def test_speed_caps_bound_the_feedback_and_the_feed_forward_is_added_after():
    ctl = WeightedResolvedRate(gain_per_s=10.0, max_linear_speed_m_s=0.1, max_angular_speed_rad_s=0.5)
    state = TipState(np.zeros(3), np.eye(3), np.eye(6, 7))
    far = PoseTarget(np.array([1.0, 0.0, 0.0]), matrix_from_rpy([0.0, 0.0, 1.0]), np.array([0.0, 0.2, 0.0]))
    v = ctl.twist(state, far)
    np.testing.assert_allclose(v[:3], [0.1, 0.2, 0.0], atol=1e-12)
    assert np.linalg.norm(v[3:]) == pytest.approx(0.5)
    six = ctl.twist(state, far._replace(v_ff=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.3])))
    assert six[5] == pytest.approx(0.5 + 0.3)


def test_bad_input_names_the_argument():
    with pytest.raises(InputError, match="weights"):
        WeightedResolvedRate(weights=(1.0, 1.0, 1.0, -1.0, 1.0, 1.0))
    with pytest.raises(InputError, match="weights"):
        WeightedResolvedRate(weights=0.0)
    with pytest.raises(InputError, match="gain_per_s"):
        WeightedResolvedRate(gain_per_s=(1.0, 2.0))
    state = TipState(np.zeros(3), np.eye(3), np.eye(6, 7))
    with pytest.raises(InputError, match="target"):
        T_SHIRT.command(state, PoseTarget(np.zeros(2), np.eye(3)))
    with pytest.raises(InputError, match="v_ff"):
        T_SHIRT.command(state, PoseTarget(np.zeros(3), np.eye(3), np.zeros(4)))
    with pytest.raises(InputError, match="jacobian"):
        T_SHIRT.command(TipState(np.zeros(3), np.eye(3), np.eye(3)), PoseTarget(np.zeros(3), np.eye(3)))

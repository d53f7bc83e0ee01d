"""The simulated user's effort model against hand computations."""

import math

import numpy as np
import pytest

from dressbot.tasks.jacket.effort import EffortParams, arm_effort
from dressbot.tasks.jacket.topview import topview_user


def _q(body, **deg):
    q = np.zeros(body.n_joints)
    for name, v in deg.items():
        q[body.joint_names.index(name)] = math.radians(v)
    return q


def test_hanging_arm_has_no_effort_but_a_straight_elbow_is_at_its_limit():
    body = topview_user()
    e = arm_effort(body, body.neutral_q() * 0.0, "right")
    assert e.range_proximity == 0.0
    assert e.gravity_torque == pytest.approx(0.0, abs=1e-9)
    assert e.effort == pytest.approx(0.0, abs=1e-9)
    assert e.range_margin_deg == pytest.approx(0.0, abs=1e-9)  # elbow fully extended: on its limit


def test_straight_arm_forward_is_full_gravity_torque_and_half_the_flexion_range():
    body = topview_user()
    q = _q(body, right_shoulder_flexion=90.0, right_elbow_flexion=30.0)
    e = arm_effort(body, q, "right")
    # range use: flexion 90 / 180, elbow 30 / 150 -> the largest is 0.5
    assert e.range_proximity == pytest.approx(0.5)
    # margin: abduction 0 is 40 deg from its lower limit; elbow 30 from 0; flexion 90 from 180
    assert e.range_margin_deg == pytest.approx(30.0)
    # gravity: upper arm horizontal, forearm and hand raised 30 deg above horizontal
    p = EffortParams()
    pts = body.points(q)
    lu = np.linalg.norm(pts["right_elbow"] - pts["right_shoulder"])
    lf = np.linalg.norm(pts["right_wrist"] - pts["right_elbow"])
    lh = np.linalg.norm(pts["right_fingertip"] - pts["right_wrist"])
    (mu, mf, mh), (cu, cf, ch) = p.mass_fractions, p.com_fractions
    c30 = math.cos(math.radians(30))
    moment = mu * cu * lu + mf * (lu + cf * lf * c30) + mh * (lu + (lf + ch * lh) * c30)
    straight = mu * cu * lu + mf * (lu + cf * lf) + mh * (lu + lf + ch * lh)
    assert e.gravity_torque == pytest.approx(moment / straight, rel=1e-9)
    assert e.effort == pytest.approx(0.5 * 0.5 + 0.5 * moment / straight)


def test_the_same_pose_costs_a_limited_arm_more():
    healthy, limited = topview_user(), topview_user(right_limitation=1.0)
    q = _q(healthy, right_shoulder_flexion=60.0, right_elbow_flexion=45.0)
    a, b = arm_effort(healthy, q), arm_effort(limited, q)
    assert a.gravity_torque == pytest.approx(b.gravity_torque)
    assert a.range_proximity == pytest.approx(60 / 180) and b.range_proximity == pytest.approx(60 / 70)
    assert b.range_margin_deg == pytest.approx(10.0)  # 10 deg below the limited 70 deg flexion

"""Read-outs of the upper body used by the seed-003 top-view data: posed geoms, four arm angles, limitation level."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.humans import UpperBody, UpperBodyParams, right_arm_limitation
from dressbot.humans.upper_body import right_arm_limitation_level

from .conftest import compile_body


def test_posed_geoms_equal_mujoco_geoms(rng):
    ub = UpperBody(UpperBodyParams(size="male_95th", yaw_rad=0.7, p_world_base=(0.3, -0.2, 0.5)))
    model, data = compile_body(ub.mjcf())
    Q = ub.sample_q(rng, 4)
    g = ub.posed_geoms(Q)
    assert g.a_m.shape == (4, len(g.names), 3) and g.R.shape == (4, len(g.names), 3, 3)
    for i in range(4):
        for name, v in ub.qpos_dict(Q[i]).items():
            data.qpos[model.joint(name).qposadr[0]] = v
        mujoco.mj_forward(model, data)
        for k, name in enumerate(g.names):
            gid = model.geom("ub_" + name).id
            np.testing.assert_allclose(g.p_m[i, k], data.geom_xpos[gid], atol=1e-9)
            xmat = data.geom_xmat[gid].reshape(3, 3)
            if g.kinds[k] == "capsule":  # the axis (MuJoCo may flip it) and the half length (size[1])
                assert abs(float(g.R[i, k][:, 2] @ xmat[:, 2])) == pytest.approx(1.0, abs=1e-9)
                half = 0.5 * np.linalg.norm(g.b_m[i, k] - g.a_m[i, k])
                assert half == pytest.approx(model.geom_size[gid][1], abs=1e-9)
            else:
                np.testing.assert_allclose(g.R[i, k], xmat, atol=1e-9)
            assert g.size_m[k, 0] == pytest.approx(model.geom_size[gid][0], abs=1e-8)  # MJCF keeps 9 digits


def test_posed_geoms_arm_capsules_are_the_part_capsules(rng):
    ub = UpperBody()
    Q = ub.sample_q(rng, 3)
    g = ub.posed_geoms(Q)
    parts = ub.part_capsule_batch(Q)
    for part in ("left_upper_arm", "right_forearm", "left_shoulder"):
        k = g.names.index(part)
        np.testing.assert_allclose(g.a_m[:, k], parts[part][0], atol=1e-12)
        np.testing.assert_allclose(g.b_m[:, k], parts[part][1], atol=1e-12)
        assert g.size_m[k, 0] == parts[part][2]


def _directions(ang: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Upper-arm and forearm directions (body frame) of the four-angle description."""
    e, h, r, el = ang.T
    d = np.stack([np.sin(e) * np.cos(h), s * np.sin(e) * np.sin(h), -np.cos(e)], axis=1)
    fwd = np.stack([np.cos(e) * np.cos(h), s * np.cos(e) * np.sin(h), np.sin(e)], axis=1)
    n = np.cos(r)[:, None] * fwd + s * np.sin(r)[:, None] * np.cross(d, fwd)
    return d, np.cos(el)[:, None] * d + np.sin(el)[:, None] * n


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize("yaw", [0.0, 0.8])
def test_arm_angles_give_their_arm_directions(rng, yaw):
    ub = UpperBody(UpperBodyParams(yaw_rad=yaw))
    lo, hi = [0.0, -0.5, -1.0, 0.0], [2.6, 1.9, 1.3, 2.4]
    left, right = rng.uniform(lo, hi, (100, 4)), rng.uniform(lo, hi, (100, 4))
    q = ub.q_from_arm_angles(left, right)
    jp = ub.joint_positions(q)
    c, s_ = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    for side, ang, s in (("left", left, 1.0), ("right", right, -1.0)):
        d_up, d_fore = _directions(ang, s)
        np.testing.assert_allclose(_unit(jp[f"{side}_elbow"] - jp[f"{side}_shoulder"]), d_up @ R.T, atol=1e-9)
        np.testing.assert_allclose(_unit(jp[f"{side}_wrist"] - jp[f"{side}_elbow"]), d_fore @ R.T, atol=1e-9)
        assert np.all(q[:, ub.joint_names.index(f"{side}_wrist_flexion")] == 0.0)
    # one pose in, one joint vector out; positive rotation is internal (forearm towards the midline)
    bent = ub.q_from_arm_angles([0.0, 0.0, 0.5, math.pi / 2], [0.0, 0.0, 0.5, math.pi / 2])
    assert bent.shape == (ub.n_joints,)
    assert bent[ub.joint_names.index("left_shoulder_rotation")] == pytest.approx(0.5)
    with pytest.raises(InputError, match="right_rad"):
        ub.q_from_arm_angles(np.zeros((2, 4)), np.zeros((3, 4)))


def test_clip_q_keeps_the_ranges(rng):
    ub = UpperBody(right_arm_limitation())
    q = ub.clip_q(rng.uniform(-4, 4, (50, ub.n_joints)))
    assert np.all(ub.within_ranges(q))


def test_limitation_level_interpolates_to_right_arm_limitation():
    healthy = UpperBody().joint_ranges()
    assert np.array_equal(UpperBody(right_arm_limitation_level(0.0)).joint_ranges(), healthy)
    full = UpperBody(right_arm_limitation_level(1.0)).joint_ranges()
    np.testing.assert_allclose(full, UpperBody(right_arm_limitation()).joint_ranges(), atol=1e-12)
    ub = UpperBody()
    i_flex = ub.joint_names.index("right_shoulder_flexion")
    half = UpperBody(right_arm_limitation_level(0.5)).joint_ranges()
    assert half[i_flex, 1] == pytest.approx(0.5 * (healthy[i_flex, 1] + full[i_flex, 1]))
    left = [i for i, n in enumerate(ub.joint_names) if n.startswith("left_")]
    np.testing.assert_array_equal(half[left], healthy[left])  # only the right arm is limited
    assert np.all(half[:, 1] <= healthy[:, 1]) and np.all(half[:, 0] == healthy[:, 0])
    with pytest.raises(InputError, match="level"):
        right_arm_limitation_level(1.5)

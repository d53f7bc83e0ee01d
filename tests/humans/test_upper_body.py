"""Seed 003 upper body: joint conventions, narrowed ranges, vectorised FK == MuJoCo, colours."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.humans import (
    BODY_PARTS,
    BODY_SIZES,
    PART_COLOURS,
    ArmRanges,
    UpperBody,
    UpperBodyParams,
    right_arm_limitation,
)

from .conftest import compile_body, mujoco_sites


def _unit(v):
    return v / np.linalg.norm(v)


def test_joint_sign_conventions():
    ub = UpperBody(UpperBodyParams(yaw_rad=0.0, p_world_base=(0.0, 0.0, 1.0)))  # facing +x, left = +y
    half = math.pi / 2
    jp = ub.joint_positions(ub.q_from_dict({"left_shoulder_flexion": half, "right_shoulder_abduction": half}))
    np.testing.assert_allclose(_unit(jp["left_elbow"] - jp["left_shoulder"]), [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(_unit(jp["right_elbow"] - jp["right_shoulder"]), [0, -1, 0], atol=1e-12)
    jp = ub.joint_positions(ub.q_from_dict({"left_shoulder_abduction": half, "left_elbow_flexion": half}))
    np.testing.assert_allclose(_unit(jp["left_elbow"] - jp["left_shoulder"]), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(_unit(jp["left_wrist"] - jp["left_elbow"]), [1, 0, 0], atol=1e-12)
    # Internal rotation swings the flexed forearm of either arm towards the midline.
    for side, medial in (("left", -1.0), ("right", 1.0)):
        q = ub.q_from_dict({f"{side}_elbow_flexion": half, f"{side}_shoulder_rotation": half / 2})
        d = ub.joint_positions(q)[f"{side}_wrist"] - ub.joint_positions(q)[f"{side}_elbow"]
        assert medial * d[1] > 0.1 and d[0] > 0.1


def test_segment_lengths_are_kept_for_random_poses(rng):
    for name, size in BODY_SIZES.items():
        ub = UpperBody(UpperBodyParams(size=name))
        jp = ub.joint_positions(ub.sample_q(rng, 50))
        for side in ("left", "right"):
            ua = np.linalg.norm(jp[f"{side}_elbow"] - jp[f"{side}_shoulder"], axis=1)
            fa = np.linalg.norm(jp[f"{side}_wrist"] - jp[f"{side}_elbow"], axis=1)
            np.testing.assert_allclose(ua, size.upper_arm_length_m)
            np.testing.assert_allclose(fa, size.forearm_length_m)


def test_batched_fk_equals_single_fk(rng):
    ub = UpperBody()
    Q = ub.sample_q(rng, 20)
    batch = ub.joint_positions(Q)
    for i in (0, 7, 19):
        single = ub.joint_positions(Q[i])
        for k, v in single.items():
            np.testing.assert_allclose(batch[k][i], v, atol=1e-12)


def test_python_fk_equals_mujoco_sites_for_random_poses(rng):
    ub = UpperBody(UpperBodyParams(size="female_5th", yaw_rad=0.4, p_world_base=(0.8, 0.1, 0.9)), prefix="u_")
    model, data = compile_body(ub.mjcf())
    assert model.njnt == ub.n_joints
    for _ in range(10):
        q = ub.sample_q(rng)
        for name, v in ub.qpos_dict(q).items():
            data.qpos[model.joint(name).qposadr[0]] = v
        mujoco.mj_forward(model, data)
        sites = mujoco_sites(model, data, "u_")
        for name, p in ub.points(q).items():
            np.testing.assert_allclose(sites[name], p, atol=1e-9)


def test_mjcf_joint_ranges_match_narrowed_ranges():
    params = right_arm_limitation(abduction_max_deg=60.0, flexion_max_deg=70.0)
    ub = UpperBody(params)
    model, _ = compile_body(ub.mjcf())
    for name, (lo, hi) in zip(ub.mjcf_joint_names, ub.joint_ranges(), strict=True):
        np.testing.assert_allclose(model.joint(name).range, [lo, hi], atol=1e-8)
    assert model.joint("ub_right_shoulder_abduction").range[1] == pytest.approx(math.radians(60.0))
    assert model.joint("ub_left_shoulder_abduction").range[1] == pytest.approx(math.radians(180.0))


def test_random_poses_respect_narrowed_ranges(rng):
    ub = UpperBody(right_arm_limitation(abduction_max_deg=45.0, flexion_max_deg=60.0))
    Q = ub.sample_q(rng, 4000)
    assert np.all(ub.within_ranges(Q))
    i_abd = ub.joint_names.index("right_shoulder_abduction")
    i_flex = ub.joint_names.index("right_shoulder_flexion")
    assert Q[:, i_abd].max() <= math.radians(45.0)
    assert Q[:, i_flex].max() <= math.radians(60.0)
    # The unrestricted left arm still uses its full range (the sampler covers it).
    j_abd = ub.joint_names.index("left_shoulder_abduction")
    assert Q[:, j_abd].max() > math.radians(170.0)
    # Same seed, same poses.
    np.testing.assert_array_equal(ub.sample_q(np.random.default_rng(3), 5), ub.sample_q(np.random.default_rng(3), 5))


def test_limited_only_narrows_and_rejects_bad_keys():
    r = ArmRanges().limited(shoulder_abduction_max=200.0)  # wider than normal: keeps the normal range
    assert r.shoulder_abduction_rad[1] == pytest.approx(math.pi)
    with pytest.raises(InputError, match="unknown limit"):
        ArmRanges().limited(shoulder_abd_max=20.0)
    with pytest.raises(InputError, match="empty range"):
        ArmRanges().limited(elbow_flexion_max=-10.0)


def test_arm_capsules_follow_the_pose(rng):
    ub = UpperBody()
    q = ub.sample_q(rng)
    jp = ub.joint_positions(q)
    caps = ub.arm_capsules("left", q)
    assert set(caps) == {"shoulder", "upper_arm", "forearm", "hand"}
    np.testing.assert_allclose(caps["upper_arm"].base, jp["left_shoulder"])
    np.testing.assert_allclose(caps["forearm"].base, jp["left_elbow"])
    np.testing.assert_allclose(caps["forearm"].tip, jp["left_wrist"])
    np.testing.assert_allclose(caps["shoulder"].tip, jp["left_shoulder"])
    assert len(ub.body_capsules(q)) == 8


def _lab(rgb):
    rgb = np.asarray(rgb[:3], dtype=float)
    lin = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    M = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = M @ lin / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_eight_part_colours_are_distinct_and_rendered():
    assert set(PART_COLOURS) == set(BODY_PARTS) and len(BODY_PARTS) == 8
    labs = [_lab(PART_COLOURS[p]) for p in BODY_PARTS]
    d = [np.linalg.norm(a - b) for i, a in enumerate(labs) for b in labs[i + 1 :]]
    assert min(d) > 40.0
    ub = UpperBody(UpperBodyParams(label_colours=True))
    model, _ = compile_body(ub.mjcf())
    for part in BODY_PARTS:
        np.testing.assert_allclose(model.geom(f"ub_{part}").rgba, PART_COLOURS[part], atol=1e-6)


def test_skeleton_of_upper_body():
    ub = UpperBody()
    sk = ub.skeleton(ub.sample_q(1))
    assert len(sk) == 25
    assert sk.tracked["ElbowRight"] and sk.states["HipRight"].name == "INFERRED"
    assert np.all(np.isnan(sk["KneeRight"]))


def test_capsule_batch_matches_single_capsules(rng):
    ub = UpperBody(UpperBodyParams(yaw_rad=1.0))
    Q = ub.sample_q(rng, 5)
    batch = ub.part_capsule_batch(Q)
    assert list(batch) == list(BODY_PARTS)
    for i in range(5):
        single = ub.body_capsules(Q[i])
        for part, (a, b, r) in batch.items():
            np.testing.assert_allclose(a[i], single[part].base, atol=1e-12)
            np.testing.assert_allclose(b[i], single[part].tip, atol=1e-12)
            assert r == single[part].radius_m
    assert ub.part_centres(Q).shape == (5, 8, 3)


def test_arm_in_trunk_flags_an_arm_through_the_body():
    ub = UpperBody()
    q_in = ub.q_from_dict({"left_shoulder_abduction": math.radians(-40.0)})
    q_out = ub.neutral_q()  # arms hanging at the sides touch the torso but are not inside it
    assert ub.arm_in_trunk(q_in) and not ub.arm_in_trunk(q_out)
    assert ub.arm_in_trunk(np.stack([q_in, q_out])).tolist() == [True, False]

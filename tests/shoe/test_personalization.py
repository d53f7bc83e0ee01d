"""Algorithm 1 recovers a known A, B; Algorithm 2 never leaves the safety limits; eqs. (4)-(7)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dressbot.core.errors import InputError
from dressbot.hri.pointing import estimate_pointing, shoe_angle
from dressbot.tasks.shoe.config import DeliveryConfig, SceneConfig
from dressbot.tasks.shoe.motion import delivery_position, knee_ankle_angle
from dressbot.tasks.shoe.personalization import (
    Adjustment,
    Calibration,
    CalibrationRoutine,
    DeliveryOffset,
    ShoeProfile,
    fit_calibration,
    load_profile,
    save_profile,
)
from dressbot.usermodel.store import ProfileStore


@given(st.floats(0.7, 1.3), st.floats(-0.4, 0.4), st.floats(-3.1, 3.1))
def test_fit_recovers_a_known_line(a: float, b: float, centre: float) -> None:
    th_c = centre + np.array([-0.3, -0.1, 0.1, 0.3])
    th_u = (th_c - b) / a  # the user's angles for a true line th_c = a th_u + b
    th_u_wrapped = np.arctan2(np.sin(th_u), np.cos(th_u))
    cal = fit_calibration(th_u_wrapped, np.arctan2(np.sin(th_c), np.cos(th_c)))
    for u, c in zip(th_u_wrapped, th_c, strict=True):
        assert math.cos(cal.correct(float(u)) - c) == pytest.approx(1.0, abs=1e-9)
    if abs(centre) < 2.0 and abs(th_u).max() < 3.0:  # no branch cut in play: A and B themselves
        assert cal.a == pytest.approx(a, rel=1e-6) and cal.b_rad == pytest.approx(b, abs=1e-6)


def test_fit_needs_distinct_angles() -> None:
    with pytest.raises(InputError):
        fit_calibration([0.1], [0.2])
    with pytest.raises(InputError):
        fit_calibration([0.1, 0.1], [0.2, 0.3])


def test_calibration_removes_a_pointing_bias_end_to_end() -> None:
    """A user whose forearm is rotated 20 deg picks the wrong shoe; after Algorithm 1 the right one."""
    shoes = {c: np.array(p) for c, p in SceneConfig().shoe_positions().items()}
    p_e = np.array([0.95, -0.35, 0.1])
    bias = math.radians(20.0)

    def wrist_towards(target: np.ndarray) -> np.ndarray:
        d = target - p_e
        az = math.atan2(d[1], d[0]) + bias
        horiz = math.hypot(d[0], d[1])
        v = np.array([math.cos(az) * horiz, math.sin(az) * horiz, d[2]])
        return p_e + 0.25 * v / np.linalg.norm(v)

    h = float(next(iter(shoes.values()))[2])
    wrong = [c for c, p in shoes.items() if estimate_pointing(p_e, wrist_towards(p), h, shoes).shoe != c]
    assert wrong, "the bias should make some selections wrong without calibration"
    routine = CalibrationRoutine(("blue", "red", "green", "yellow"))
    while not routine.done:
        c = routine.next_shoe
        assert c is not None
        p_w = wrist_towards(shoes[c])
        from dressbot.hri.pointing import user_angle

        routine.add(user_angle(p_e, p_w), shoe_angle(p_e, shoes[c]))
    cal = routine.result()
    assert cal.a == pytest.approx(1.0, abs=1e-6)
    for c, p in shoes.items():
        est = estimate_pointing(p_e, wrist_towards(p), h, shoes, a=cal.a, b_rad=cal.b_rad)
        assert est.shoe == c


@settings(max_examples=60)
@given(st.lists(st.tuples(st.sampled_from(["forward", "back", "up", "down"]), st.floats(0.0, 20.0)),
                max_size=12),
       st.floats(0.2, 0.6), st.floats(0.0, 0.5))
def test_adjustment_never_leaves_the_safety_limits(moves: list[tuple[str, float]], dxy: float, dz: float) -> None:
    cfg = DeliveryConfig()
    adj = Adjustment(DeliveryOffset(dxy, dz), cfg)
    for direction, duration in moves:
        adj.start(direction)
        for _ in range(4):
            off = adj.advance(duration / 4)
            assert cfg.d_xy_limits_m[0] <= off.d_xy_m <= cfg.d_xy_limits_m[1]
            assert cfg.d_z_limits_m[0] <= off.d_z_m <= cfg.d_z_limits_m[1]
        adj.stop()


def test_adjustment_moves_at_the_set_speed_and_stops() -> None:
    adj = Adjustment(DeliveryOffset(0.4, 0.3), DeliveryConfig(adjust_speed_m_s=0.05))
    adj.start("up")
    assert adj.time_to_limit_s() == pytest.approx(4.0)
    assert adj.advance(1.0).d_z_m == pytest.approx(0.35)
    adj.stop()
    assert adj.advance(5.0).d_z_m == pytest.approx(0.35)
    adj.start("forward")
    assert adj.advance(2.0).d_xy_m == pytest.approx(0.3)  # forward: shoe closer to the foot
    assert adj.advance(10.0).d_xy_m == pytest.approx(0.2) and adj.at_limit and adj.direction is None


def test_delivery_pose_equations() -> None:
    p_k, p_a = np.array([1.0, -0.36, -0.14]), np.array([0.7, -0.36, -0.44])
    assert knee_ankle_angle(p_a, p_k) == pytest.approx(math.pi)
    p_r = delivery_position(p_a, p_k, DeliveryOffset(0.4, 0.5))
    np.testing.assert_allclose(p_r, [0.3, -0.36, 0.06], atol=1e-12)
    # the offset follows the knee-ankle axis in the xy plane
    p_a2 = p_k + np.array([-0.2, 0.2, -0.3])
    p_r2 = delivery_position(p_a2, p_k, DeliveryOffset(0.4, 0.5))
    assert math.hypot(*(p_r2 - p_a2)[:2]) == pytest.approx(0.4)
    assert knee_ankle_angle(p_a2, p_k) == pytest.approx(3 * math.pi / 4)
    assert p_r2[2] - p_a2[2] == pytest.approx(0.5)


def test_profile_round_trip_and_invalid_profile(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    prof, msg = load_profile(store, "ana")
    assert prof == ShoeProfile(Calibration(), DeliveryOffset(0.4, 0.5)) and msg and "no 'shoe' profile" in msg
    mine = ShoeProfile(Calibration(1.1, -0.2, 3.0), DeliveryOffset(0.35, 0.42), True, True)
    save_profile(store, "ana", mine)
    got, msg = load_profile(store, "ana")
    assert got == mine and msg is None
    store.write("bob", "shoe", {**mine.to_payload(), "d_xy_m": 0.9}, schema_version=1)  # beyond the limits
    got, msg = load_profile(store, "bob")
    assert got.offset == DeliveryOffset(0.4, 0.5) and msg and "safety limits" in msg


def test_elevation_extension_fit_and_target_by_hand() -> None:
    """The labelled extension beyond Algorithm 1: phi^c = C phi^u + D, and the corrected ray's target."""
    import math

    import numpy as np

    from dressbot.tasks.shoe.personalization import Calibration, CalibrationRoutine, fit_elevation

    c, d = fit_elevation([-0.2, -0.3, -0.4], [-0.3, -0.45, -0.6])  # exactly phi^c = 1.5 phi^u
    assert c == pytest.approx(1.5) and d == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(InputError):
        fit_elevation([-0.2, -0.2], [-0.3, -0.4])
    # elbow at (1, 0, 0.5), forearm level in azimuth pi (towards -x) and 10 deg down; with C = 1,
    # D = -10 deg the corrected ray goes 20 deg down and meets z = 0 at 0.5 / tan(20 deg) from the elbow
    e = np.array([1.0, 0.0, 0.5])
    w = e + np.array([-math.cos(math.radians(10)), 0.0, -math.sin(math.radians(10))]) * 0.3
    cal = Calibration(ref_rad=math.pi, elev_b_rad=math.radians(-10.0), use_elevation=True)
    th_u, th_c, p_c = cal.target(e, w, 0.0)
    assert th_c == pytest.approx(math.pi)
    np.testing.assert_allclose(p_c, [1.0 - 0.5 / math.tan(math.radians(20.0)), 0.0, 0.0], atol=1e-9)
    # without use_elevation the paper's eq. (2) target at 0.5 / tan(10 deg)
    _, _, p_paper = Calibration(ref_rad=math.pi, elev_b_rad=math.radians(-10.0)).target(e, w, 0.0)
    assert p_paper[0] == pytest.approx(1.0 - 0.5 / math.tan(math.radians(10.0)))
    # the routine records both pairs from the gesture and fits the elevation line with the azimuth one
    r = CalibrationRoutine(("blue", "red", "green", "yellow"))
    for y in (-0.3, -0.1, 0.1, 0.3):
        shoe = np.array([0.0, y, 0.0])
        wrist = e + 0.3 * (shoe + np.array([0.0, 0.0, 0.25]) - e) / np.linalg.norm(shoe - e)  # aims high
        r.add_gesture(e, wrist, shoe)
    cal2 = r.result()
    assert cal2.elev_a != 1.0 or cal2.elev_b_rad != 0.0
    for y in (-0.3, 0.3):
        shoe = np.array([0.0, y, 0.0])
        wrist = e + 0.3 * (shoe + np.array([0.0, 0.0, 0.25]) - e) / np.linalg.norm(shoe - e)
        from dataclasses import replace

        _, _, got = replace(cal2, use_elevation=True).target(e, wrist, 0.0)
        assert np.linalg.norm(got - shoe) < 0.03  # the aim-high error is largely removed


def test_algorithm1_on_eye_fingertip_pointing_fixes_the_azimuth_but_keeps_the_overshoot() -> None:
    """Why Algorithm 1 as written does not help our pointers (docs/shoe.md, issue 16 follow-up): fitted on
    noise-free gestures of a person who aims from between shoulder and eye, eq. (8) maps the forearm's
    azimuth onto the elbow->shoe azimuth, but eqs. (9)-(10) keep the raw distance, which overshoots."""
    from dataclasses import replace

    from dressbot.hri.pointing import pointing_target, user_angle, wrap_angle
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.participants import SimulatedUser, make_participants
    from dressbot.tasks.shoe.personalization import CalibrationRoutine

    cfg = AssistConfig()
    shoes = {c: np.asarray(p, dtype=float) for c, p in cfg.scene.shoe_positions().items()}
    h = float(np.mean([p[2] for p in shoes.values()]))
    base = np.array([0.0, 0.0, cfg.scene.robot_base_z_m])
    person = replace(make_participants(2019, 12)[0], scatter_rad=0.0, eye_weight=0.6, reach_fraction=0.95)
    user = SimulatedUser(person, {}, cfg, np.random.default_rng(0))
    arms = {}
    routine = CalibrationRoutine(cfg.scene.colors)
    for c in cfg.scene.colors:
        user.point_at(shoes[c])
        arms[c] = (user.gesture.elbow - base, user.gesture.wrist - base)
        routine.add_gesture(*arms[c], shoes[c])
    cal = routine.result()
    for c, (e, w) in arms.items():
        raw_err = wrap_angle(user_angle(e, w) - shoe_angle(e, shoes[c]))
        assert math.degrees(abs(raw_err)) > 1.0  # the eye-shoulder parallax turns the forearm
        # the azimuth error is nearly linear in the azimuth over the row, so the 4-point line leaves
        # < 0.1 deg (measured: < 0.02 deg for this person; raw errors 4.8-5.3 deg)
        assert abs(wrap_angle(cal.correct(user_angle(e, w)) - shoe_angle(e, shoes[c]))) < math.radians(0.1)
        th_u, th_c, p_c = cal.target(e, w, h)
        p_t = pointing_target(e, w, h)
        d_true = math.hypot(*(shoes[c] - e)[:2])
        d_c = math.hypot(*(p_c - e)[:2])
        assert d_c == pytest.approx(math.hypot(*(p_t - e)[:2]))  # eq. (9): the raw distance is kept
        assert d_c > 1.3 * d_true  # and it overshoots the shoe (measured: 1.7-2.4 x)

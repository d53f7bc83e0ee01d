"""The assistant session end to end on the kinematic WAM (and the MuJoCo WAM where marked): scripted
deliveries, calibration and adjustment stored per user, thread-safe abort/stop requests, skeleton
tracking, grasping through the robot protocol."""

from __future__ import annotations

import math
import threading
from pathlib import Path

import numpy as np
import pytest

from dressbot.core.transforms import make_transform
from dressbot.humans import SeatedUser, SeatedUserParams
from dressbot.perception.skeleton_tracking import SkeletonTracker, TrackingConfig
from dressbot.sim.interfaces import GraspStatus
from dressbot.sim.world import look_at
from dressbot.tasks.shoe.assist import ScriptRunner, make_session
from dressbot.tasks.shoe.backends import KinematicShoeBackend, SimShoeBackend
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.fsm import State
from dressbot.tasks.shoe.motion import approach_waypoints
from dressbot.tasks.shoe.personalization import load_profile
from dressbot.usermodel.store import ProfileStore

#: one delivery; each pick, delivery and release is read back and confirmed with "yes"
DELIVERY = ["begin", "take the blue shoe", "yes", "dress me", "yes", "extend", "wait 1", "stop", "that's ok", "yes",
            "withdraw"]
#: DELIVERY[:TO_FOLLOW] ends in the state follow
TO_FOLLOW = 7


def run(lines: list[str], user: str | None = None, store: Path | None = None):  # type: ignore[no-untyped-def]
    s, _ = make_session(user, str(store) if store else None, None, silent=True, robot="kinematic")
    r = ScriptRunner(s, seed=3)
    for line in lines:
        r.run_line(line)
    return s, r


def test_scripted_delivery_of_two_shoes() -> None:
    s, _ = run([*DELIVERY, "begin", "point green", "take this shoe", "yes", "lower", "dress me", "yes", "extend",
                "wait 1", "stop", "that's ok", "yes"])
    assert s.state is State.FINISH and s.fsm.holding is None
    assert s.fsm.available == {"red", "yellow"}
    assert s.log.wrong_picks == 0 and s.clock_s > 20.0


def test_delivery_pose_follows_the_ankle() -> None:
    s, r = run(DELIVERY[:TO_FOLLOW])
    assert s.state is State.FOLLOW
    sk = r.user._skeleton()
    target = s.delivery_target()
    assert target is not None
    # eq. (7): 0.4 m from the ankle in the xy plane, 0.5 m above it (up to the tracking noise)
    assert math.hypot(*(target - sk["AnkleRight"])[:2]) == pytest.approx(0.4, abs=0.03)
    assert target[2] - sk["AnkleRight"][2] == pytest.approx(0.5, abs=0.03)
    assert np.linalg.norm(s.robot.tip_position() - target) < 0.05


@pytest.mark.parametrize("lines", [
    [],  # follow
    ["stop"],  # wait_finish
    ["move up", "yes", "wait 0.5"],  # follow, adjusting
    ["stop", "move forward", "yes", "wait 0.5"],  # wait_finish, adjusting
], ids=["follow", "wait_finish", "follow_adjusting", "wait_finish_adjusting"])
def test_withdrawn_foot_sends_the_robot_home(lines: list[str]) -> None:
    s, r = run([*DELIVERY[:TO_FOLLOW], *lines])
    assert s.state in (State.FOLLOW, State.WAIT_FINISH)
    r.run_line("withdraw")
    r.run_line("wait 0.5")  # the recogniser needs the change to hold for 3 frames
    assert s.state is State.PICK and s.fsm.holding == "blue" and s.fsm.adjusting is None
    # home up to the IK tolerance (1 mm) and the joint move's reach tolerance (2 mrad per joint)
    np.testing.assert_allclose(s.robot.tip_position(), s.config.motion.home_m, atol=0.01)
    offset = s.delivery_offset
    r.run_line("wait 1")
    assert s.delivery_offset == offset  # the adjustment stopped when the foot went away
    # the robot waits for the next instruction, then delivers again
    for line in ["extend", "wait 1"]:
        r.run_line(line)
    assert s.state is State.PICK
    for line in ["withdraw", "dress me", "yes", "extend", "wait 1"]:
        r.run_line(line)
    assert s.state is State.FOLLOW


def test_calibration_and_adjustment_are_stored_and_reused(tmp_path: Path) -> None:
    db = tmp_path / "profiles.sqlite3"
    lines = ["calibrate pointing"]
    for c in ("blue", "red", "green", "yellow"):
        lines += [f"point {c}", "that's ok", "lower"]
    lines += ["begin", "take the blue shoe", "yes", "dress me", "yes", "extend", "move down", "yes", "wait 2", "stop",
              "stop", "move forward", "yes", "wait 1", "stop", "that's ok", "yes"]
    s, _ = run(lines, user="ana", store=db)
    assert s.profile.calibrated and s.profile.adjusted
    assert s.profile.offset.d_z_m < 0.45 and s.profile.offset.d_xy_m < 0.38
    # a neutral pointer: the fit is close to the identity
    assert s.profile.calibration.a == pytest.approx(1.0, abs=0.25)
    stored, msg = load_profile(ProfileStore(db), "ana")
    assert msg is None and stored == s.profile
    s2, _ = make_session("ana", str(db), None, silent=True, robot="kinematic")  # a later session starts from it
    assert s2.profile == s.profile


def test_stop_during_calibration_cancels_it(tmp_path: Path) -> None:
    s, _ = run(["calibrate pointing", "point blue", "that's ok", "stop"], user="bob", store=tmp_path / "p.db")
    assert s.state is State.STOP and not s.profile.calibrated


@pytest.mark.parametrize("upto", [1, 3, 5, 6, 8])
def test_abort_request_from_another_thread(upto: int) -> None:
    s, r = run(DELIVERY[:upto])
    t = threading.Thread(target=s.request_abort)
    t.start()
    t.join()
    assert s.interrupt_requested()
    r.run_line("wait 0.2")  # the next session call polls the request
    assert s.state is State.ABORT and not s.interrupt_requested()
    np.testing.assert_allclose(s.robot.tip_position(), s.config.motion.home_m, atol=0.01)


def test_stop_request_during_follow_waits_for_the_foot() -> None:
    s, r = run(DELIVERY[:TO_FOLLOW])
    s.request_stop()
    s.poll()
    assert s.state is State.WAIT_FINISH


def test_rejected_utterance_asks_again() -> None:
    s, _ = run(["begin", "take the purple shoe"])
    assert s.state is State.STOP and s.log.rejected_inputs == 1
    assert s.speaker.history[-1].key == "repeat"


def test_tracker_selects_the_closest_of_several_users() -> None:
    T_cam = make_transform(look_at((4.0, 0, 0.5), (0.0, 0, 0.5)), np.array([4.0, 0, 0.5]))
    near = SeatedUser(SeatedUserParams(p_world_seat=(1.0, 0.0, 0.0))).skeleton()
    far = SeatedUser(SeatedUserParams(p_world_seat=(2.0, 0.5, 0.0))).skeleton()
    tr = SkeletonTracker(T_cam, TrackingConfig(frame_loss=0.0, joint_dropout=0.0, joint_noise_m=0.0), seed=1)
    frame = tr.observe(0.0, {7: far, 3: near})
    assert frame is not None and frame.user_id == 3 and frame.user_ids == (3, 7)
    np.testing.assert_allclose(frame.skeleton["AnkleRight"], near["AnkleRight"])
    assert not tr.due(0.05) and tr.due(0.1)  # 10 Hz


def test_tracker_noise_dropouts_and_field_of_view() -> None:
    T_cam = make_transform(look_at((4.0, 0, 0.5), (0.0, 0, 0.5)), np.array([4.0, 0, 0.5]))
    sk = SeatedUser(SeatedUserParams(p_world_seat=(1.0, 0.0, 0.0))).skeleton()
    tr = SkeletonTracker(T_cam, TrackingConfig(frame_loss=0.0, joint_dropout=0.1, joint_noise_m=0.01), seed=2)
    errs, missing = [], 0
    for i in range(200):
        f = tr.observe(i * 0.1, {1: sk})
        assert f is not None
        p = f.joint("ElbowRight")
        if p is None:
            missing += 1
        else:
            errs.append(p - sk["ElbowRight"])
    assert 0.04 < missing / 200 < 0.2
    assert np.std(np.array(errs)) == pytest.approx(0.01, rel=0.2)
    behind = SkeletonTracker(make_transform(np.eye(3), np.array([3.0, 0, 0.5])), seed=0)  # looks along +z
    assert behind.observe(0.0, {1: sk}) is None


@pytest.mark.slow
def test_mujoco_wam_picks_the_requested_shoe_and_hsv_sees_it_gone() -> None:
    s, backend = make_session(None, None, None, silent=True, robot="sim")
    r = ScriptRunner(s, seed=1, backend=backend)
    for line in ["begin", "point green", "take this shoe", "yes", "lower"]:
        r.run_line(line)
    robot = s.robot
    assert s.fsm.holding == "green" and backend.carried_shoe() == "green"
    assert robot.grasps == [GraspStatus.HOLDING]  # what the gripper reports
    assert max(robot.tracking_errors_m) < 0.01
    assert "green" not in s._shoes()  # the HSV recogniser no longer sees it on the platform
    for line in ["dress me", "yes", "extend", "wait 1"]:
        r.run_line(line)
    assert s.state is State.FOLLOW
    target = s.delivery_target()
    assert target is not None and np.linalg.norm(robot.tip_position() - target) < 0.04
    s.request_abort()
    r.run_line("wait 0.2")
    assert s.state is State.ABORT
    np.testing.assert_allclose(robot.tip_position(), s.config.motion.home_m, atol=0.01)


def _pick_blue(backend: SimShoeBackend | KinematicShoeBackend, marker: np.ndarray) -> float:
    """Approach ``marker`` (blue's, or another shoe's), grasp, and lift to the approach point."""
    m = backend.motion
    pts = approach_waypoints(marker, backend.config.motion.approach_height_m)
    return m.move_through(pts) + m.close_gripper() + m.move_through([pts[0]])


def test_mujoco_wam_grasps_and_reset_restores_the_world() -> None:
    cfg = AssistConfig()
    backend = SimShoeBackend(cfg, timestep_s=0.004, control_period_s=0.02)
    backend.reset()
    robot = backend.motion
    before = backend.scene.marker_positions_robot()
    t = _pick_blue(backend, before["blue"])
    assert backend.carried_shoe() == "blue" and robot.grasps == [GraspStatus.HOLDING]
    assert t > 1.0 and robot.motion_time_s == pytest.approx(t)
    lifted = backend.scene.marker_positions_robot()["blue"]
    assert lifted[2] - before["blue"][2] > 0.1  # the welded shoe came up with the gripper
    backend.reset()
    assert backend.carried_shoe() is None and robot.releases == [] and robot.motion_time_s == 0.0
    assert robot.grasp_status() is GraspStatus.OPEN
    after = backend.scene.marker_positions_robot()
    for c in cfg.scene.colors:
        np.testing.assert_allclose(after[c], before[c], atol=2e-3)
    np.testing.assert_allclose(robot.tip_position(), cfg.motion.home_m, atol=5e-3)


def test_mujoco_wam_puts_a_rigid_shoe_back_without_pressing_it_into_the_platform() -> None:
    # the put-back of a wrong pick (sixth session): at the approach speed the MuJoCo WAM's descent ends
    # up to 18 mm below its goal, and letting go at the grasp point pressed the welded box into the
    # platform with 47-92 N (a force-limit stop at every put-back); now: down at the place speed to a
    # release point 1 cm above, let go there
    cfg = AssistConfig()
    backend = SimShoeBackend(cfg, timestep_s=0.004, control_period_s=0.02)
    backend.reset()
    robot, arm = backend.motion, backend.robot.arm("arm")
    before = backend.scene.marker_positions_robot()
    peak, step = [0.0], backend.robot.step

    def step_and_read_force() -> None:
        step()
        peak[0] = max(peak[0], float(np.linalg.norm(arm.estimated_wrench()[:3])))

    backend.robot.step = step_and_read_force  # type: ignore[method-assign]
    for color in ("blue", "yellow"):  # the row's two ends
        _pick_blue(backend, before[color])
        robot.move_through([np.array(cfg.motion.home_m)])
        assert backend.carried_shoe() == color
        peak[0] = 0.0
        robot.put_back(before[color])  # a SafetyStop would raise here
        assert peak[0] < 15.0  # the force limit is 40 N
        assert backend.carried_shoe() is None and robot.grasp_status() is GraspStatus.OPEN
        after = backend.scene.marker_positions_robot()[color]
        np.testing.assert_allclose(after, before[color], atol=2e-3)  # it dropped 1 cm onto its place


def test_mujoco_wam_letting_go_at_the_grasp_point_at_approach_speed_trips_the_force_limit() -> None:
    # the put-back before the sixth session (the mechanism the test above guards against)
    from dataclasses import replace

    from dressbot.control.safety import SafetyStop
    from dressbot.tasks.shoe.motion import JOINT_SPEED_RAD_S

    cfg = AssistConfig()
    cfg = replace(cfg, motion=replace(cfg.motion, release_clearance_m=0.0, place_speed_rad_s=JOINT_SPEED_RAD_S))
    backend = SimShoeBackend(cfg, timestep_s=0.004, control_period_s=0.02)
    backend.reset()
    marker = backend.scene.marker_positions_robot()["blue"]
    _pick_blue(backend, marker)
    backend.motion.move_through([np.array(cfg.motion.home_m)])
    with pytest.raises(SafetyStop, match="force_limit"):
        backend.motion.put_back(marker)


def test_kinematic_wam_grasps_only_within_reach_and_carries_the_shoe() -> None:
    cfg = AssistConfig()
    backend = KinematicShoeBackend(cfg, control_period_s=0.02)
    robot = backend.motion
    marker = np.array(cfg.scene.shoe_positions()["blue"])
    _pick_blue(backend, marker)
    assert robot.grasps == [GraspStatus.HOLDING] and backend.carried_shoe() == "blue"
    carried = backend.shoes.positions["blue"] - backend.robot.base_pose().p
    assert carried[2] - marker[2] > 0.1  # the shoe came up with the gripper
    robot.open_gripper()
    assert robot.releases == [GraspStatus.HOLDING] and robot.released_bodies == ["blue"]
    assert backend.carried_shoe() is None and robot.grasp_status() is GraspStatus.OPEN
    # let go above the platform, it drops onto it under the gripper
    dropped = backend.shoes.positions["blue"] - backend.robot.base_pose().p
    assert dropped[2] == pytest.approx(marker[2], abs=1e-9)
    np.testing.assert_allclose(dropped[:2], marker[:2], atol=1e-3)  # under the gripper (IK within 1 mm)
    # closing 0.15 m above a marker (out of the 5 cm reach) grasps nothing
    backend.reset()
    robot.move_through([approach_waypoints(marker, 0.15)[0]])
    robot.close_gripper()
    assert robot.grasps == [GraspStatus.CLOSED_EMPTY] and backend.carried_shoe() is None


def test_stop_request_halts_a_move_in_progress() -> None:
    cfg = AssistConfig()
    backend = KinematicShoeBackend(cfg, control_period_s=0.02)
    robot = backend.motion
    t0 = backend.robot.now()
    robot.should_stop = lambda: backend.robot.now() - t0 >= 0.2 - 1e-9  # a request 0.2 s into the move
    far = np.array(cfg.scene.shoe_positions()["yellow"]) + [0.0, 0.0, 0.15]
    t = robot.move_through([far, np.array(cfg.motion.home_m)])
    assert t == pytest.approx(0.2)  # ended at the request, the second point skipped
    assert len(robot.tracking_errors_m) == 1 and robot.tracking_errors_m[0] > 0.05
    q = backend.robot.arm("arm").q()
    backend.robot.step()  # halted: the arm holds where it stopped
    np.testing.assert_array_equal(backend.robot.arm("arm").q(), q)

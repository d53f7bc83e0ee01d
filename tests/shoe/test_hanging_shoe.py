"""The MuJoCo hanging shoe (``tasks.shoe.hanging_shoe``, issue 16 item 2): the shoe hangs from the gripper by
its ribbon, its load reaches the WAM's joints, and the foot's push gives the outcome from MuJoCo contact."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dressbot.core.errors import InputError
from dressbot.tasks.shoe import hanging_shoe as hs
from dressbot.tasks.shoe.shoe_fit import Shoe

#: the 50th-percentile male foot capsule (SeatedUser at 1.74 m): segment, radius [m]
SEG_M, R_M = 0.26448, 0.03967


def _inside_box(p: np.ndarray, box: hs.ClogBox) -> bool:
    return bool(np.all(np.abs(p - np.asarray(box.pos)) < np.asarray(box.half) - 1e-9))


def test_clog_walls_leave_the_interior_and_the_opening_free() -> None:
    shoe = Shoe.for_foot(SEG_M, R_M)
    boxes = hs.clog_boxes(shoe)
    rng = np.random.default_rng(0)
    lo = np.array([0.0, -shoe.width_m / 2, 0.0])
    hi = np.array([shoe.length_m, shoe.width_m / 2, shoe.height_m])
    for p in rng.uniform(lo, hi, size=(500, 3)):  # the interior is empty
        assert not any(_inside_box(p, b) for b in boxes)
    above = shoe.height_m + hs.WALL_M / 2
    for x in np.linspace(0.01, shoe.opening_length_m - 0.01, 10):  # the opening: nothing over the rear top
        assert not any(_inside_box(np.array([x, 0.0, above]), b) for b in boxes)
    for x in np.linspace(shoe.opening_length_m + 0.01, shoe.length_m - 0.01, 10):  # the toe cap: covered
        assert any(_inside_box(np.array([x, 0.0, above]), b) for b in boxes)
    # the ribbon is longer than the half-span, and the rim hangs by Pythagoras
    a = shoe.width_m / 2 + hs.WALL_M / 2
    assert hs.hang_depth_m(shoe) == pytest.approx(math.sqrt(hs.RIBBON_HALF_M**2 - a**2))


def test_ribbon_shorter_than_the_shoe_is_refused() -> None:
    with pytest.raises(InputError):
        hs.hang_depth_m(Shoe(0.3, 0.3, 0.1, 0.15))


def test_the_markers_stand_where_the_scene_expects_them() -> None:
    from dressbot.tasks.shoe.config import AssistConfig, SceneConfig

    scene = hs.hanging_config(AssistConfig()).scene
    for seg, r in ((0.2356, 0.0353), (SEG_M, R_M), (0.2964, 0.0445)):  # 1.55, 1.74, 1.95 m participants
        shoe = Shoe.for_foot(seg, r)
        loop = hs.loop_height_m(scene, shoe)
        assert loop >= hs.MIN_LOOP_HEIGHT_M
        top = hs.SOLE_M + shoe.height_m + hs.WALL_M + loop + hs.MARKER_THICKNESS_M
        assert top == pytest.approx(scene.ribbon_height_m)
    with pytest.raises(InputError):  # the rigid boxes' 0.09 m marker height is below any clog's cap
        hs.loop_height_m(SceneConfig(), Shoe.for_foot(SEG_M, R_M))


@pytest.fixture(scope="module")
def carried() -> object:
    """The MuJoCo WAM after picking up the red shoe by its ribbon and putting it back (a wrong pick
    returned), then picking up the blue one and carrying it to a delivery point."""
    from dressbot.tasks.shoe.backends import SimShoeBackend
    from dressbot.tasks.shoe.config import AssistConfig
    from dressbot.tasks.shoe.motion import approach_waypoints
    from dressbot.tasks.shoe.scene import HangingShoes

    cfg = hs.hanging_config(AssistConfig())
    shoe = Shoe.for_foot(SEG_M, R_M)
    from dressbot.tasks.shoe.study import SIM_CONTROL_PERIOD_S, SIM_TIMESTEP_S

    # the study's physics timestep and control period
    backend = SimShoeBackend(cfg, SIM_TIMESTEP_S, SIM_CONTROL_PERIOD_S, hanging=HangingShoes(shoe, SEG_M, R_M))
    m = backend.motion
    markers = backend.scene.marker_positions_robot()
    red = approach_waypoints(markers["red"], cfg.motion.approach_height_m)
    m.move_through(red)
    m.close_gripper()
    m.move_through([red[0], np.array(cfg.motion.home_m)])
    backend.red_carried = backend.carried_shoe()
    m.move_through(red)  # put back where it was grasped: raises SafetyStop if the fingers pressed the cap
    m.open_gripper()
    m.move_through([red[0]])
    for _ in range(50):
        backend.robot.step()
    backend.red_after = hs.clog_pose(backend.robot.sim.world, "red")
    blue = approach_waypoints(markers["blue"], cfg.motion.approach_height_m)
    m.move_through(blue)
    m.close_gripper()
    m.move_through([markers["blue"] + np.array([0.0, 0.0, 0.3]), np.array([0.75, -0.45, 0.0])])
    yield backend
    backend.close()


def test_a_shoe_put_back_stands_on_the_platform_again(carried: object) -> None:
    """A wrong pick is put back where it was grasped: the clog lands first, the loop comes down on its cap
    and the fingers open above it (the fixture's moves end in no force-limit stop)."""
    b = carried
    assert b.red_carried == "red"
    o, R = b.red_after
    sc = b.config.scene
    assert o[2] == pytest.approx(sc.robot_base_z_m + sc.platform_h_m + hs.SOLE_M, abs=0.005)  # on the platform
    assert R[2, 2] > math.cos(math.radians(3.0))  # upright
    assert abs(o[1] - sc.shoe_positions()["red"][1]) < 0.06  # near its place (the swing of the put-down)


def test_the_shoe_hangs_from_the_gripper_by_its_ribbon(carried: object) -> None:
    b = carried
    assert b.carried_shoe() == "blue"  # the ribbon's segment is welded, the clog hangs
    world = b.robot.sim.world
    for _ in range(100):  # let the swing of the stop decay a little (2 s)
        b.robot.step()
    shoe = b.hanging.shoe
    o, R = hs.clog_pose(world, "blue")
    grasp = world.site_position("shoe_blue_grasp")
    anchors = [o + R @ hs.ribbon_anchor(shoe, s) for s in (1.0, -1.0)]
    mid = 0.5 * (anchors[0] + anchors[1])
    # the rim hangs the ribbon's depth below the grasped segment (the rope limit's softness: a few mm)
    loop = hs.loop_height_m(b.config.scene, shoe)
    assert grasp[2] - mid[2] == pytest.approx(hs.hang_depth_m(shoe) + loop + hs.MARKER_THICKNESS_M, abs=0.008)
    assert np.linalg.norm((mid - grasp)[:2]) < 0.02  # under the gripper
    assert abs(R[2, 0]) < math.sin(math.radians(5.0))  # level (centre of mass under the ribbon's ends)
    # its weight reaches the arm's joints through the weld: the external torques are J^T (m g)
    arm = world.arm("arm")
    tau = arm.external_joint_torques()
    expect = arm.jacobian()[:3].T @ np.array([0.0, 0.0, -(hs.CLOG_MASS_KG + hs.RIBBON_SEGMENT_KG) * 9.81])
    assert np.linalg.norm(tau - expect) < 0.15 * np.linalg.norm(expect)


@pytest.mark.parametrize(("error_xy_m", "outcome"), [
    ((0.0, 0.0), "on"),  # at the opening's centre
    ((-0.04, 0.03), "on"),  # off centre but over the opening: the rim gives (the shoe is pushed aside)
    ((0.0, 0.075), "dropped"),  # beside the shoe
    ((0.16, 0.0), "dropped"),  # onto the toe cap
])
def test_the_foot_goes_in_through_the_opening_only(carried: object, error_xy_m: tuple[float, float],
                                                   outcome: str) -> None:
    b = carried
    got = b.push_foot_in(error_xy_m, 1.0)
    for _ in range(75):  # the shoe comes back to rest under the gripper for the next case
        b.robot.step()
    assert got == outcome


def test_the_participant_pushes_into_the_mujoco_shoe(carried: object) -> None:
    """With ``foot_in_world`` set (``study.hang_for_participant``), the participant's push goes to MuJoCo
    with the placement error drawn from its own stream, and the outcome is recorded."""
    from dressbot.tasks.shoe.assist import neutral_participant
    from dressbot.tasks.shoe.participants import SimulatedUser

    b = carried
    user = SimulatedUser(neutral_participant(), {}, b.config, 7)
    calls: list[tuple[tuple[float, float], float]] = []

    def push(err: tuple[float, float], wait_s: float) -> str:
        calls.append((err, wait_s))
        return b.push_foot_in(err, wait_s)

    user.foot_in_world = push
    ok = user.push_foot_in(0.0, wait_s=0.4)
    assert len(calls) == 1 and calls[0][1] == 0.4
    assert max(abs(e) for e in calls[0][0]) < 0.06  # a placement error of the participant's few cm
    assert ok and user.outcomes == ["on"]  # aimed at the opening's centre, off by a few cm: on


def test_study_refuses_the_mujoco_shoe_without_the_mujoco_wam() -> None:
    from dressbot.tasks.shoe.study import _profile

    with pytest.raises(InputError):
        _profile("quick", None, "mujoco")  # the quick profile's kinematic WAM has no world to hang it in
    assert _profile("quick", "sim", "mujoco").shoe == "mujoco"
    assert _profile("quick", None).shoe == "geometric"

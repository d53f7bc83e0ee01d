"""The shoe hanging from the gripper by its ribbon in MuJoCo, and the foot pushed into it (issue 16 item 2).

An option beside the geometric model of :mod:`dressbot.tasks.shoe.shoe_fit` (the default): here the swing
of the shoe and the contact between foot and shoe come from MuJoCo, and "on" is the same geometric test
(:func:`~dressbot.tasks.shoe.shoe_fit.capsule_inside`) applied to the poses MuJoCo ends with.

**Bodies** (one set per shoe colour ``c``; the scene's MJCF, :func:`hanging_shoes_mjcf`):

- ``shoe_<c>``: the ribbon's grasped middle segment (3 cm x 6 cm with the colour marker, seed 002
  §II-C6), standing as a loop on the toe cap (``loop_height_m``: the marker at the scene's
  ``ribbon_height_m``, :data:`MARKER_HEIGHT_M` in the studies); a free body carrying the grasp site
  ``shoe_<c>_grasp``. It is the graspable body: closing the gripper at the marker welds *it*
  (``SceneBuilder.add_graspable``), not the shoe.
- ``shoe_<c>_clog``: the clog, a free body built from boxes around the interior of
  :class:`~dressbot.tasks.shoe.shoe_fit.Shoe` (insole, heel, toe and side walls, a toe cap over the front
  of the top; the opening is the rest of the top). Its body frame *is* the shoe frame of ``shoe_fit`` (x
  heel->toe, y left, z up, origin at the interior's heel end on the insole centre line), so foot poses
  read from MuJoCo go straight into the geometric test.
- two spatial tendons ``shoe_<c>_ribbon_l/_r``, the ribbon's halves, from the grasped segment to the top
  of each side wall ``ANCHOR_FORWARD_M`` in front of the opening. The segment lies on the toe cap above
  them while the shoe stands on the platform, so a shoe put back lands under the gripper as it stood.
  Each half is limited to ``RIBBON_HALF_M`` (half the 17 cm ribbon): slack while the shoe stands, a rope
  when it hangs. The clog's centre of mass is under the anchors (the ribbon is fixed where the shoe
  balances), so it hangs level, its rim ``sqrt(0.085^2 - a^2)`` below the segment for a half-span ``a``
  between the side walls (6.7-7.0 cm; the geometric model rounds this to 8.5 cm).
- ``participant_foot``: a mocap capsule with the participant's foot (``SeatedUser.foot_capsule``: heel
  at the body origin, toe along +x), parked below the floor until the participant pushes it in.

**Collision bits**: the clogs collide with the world (platform, floor), the robot and the foot; the
ribbon segments with the clogs and the foot only (never with the gripper that welds them); the foot only
with shoes (bit :data:`SHOE_CONTYPE`, outside the table of ``core.collision``, whose world/robot/person/
prop bits are unchanged). The scene's seated user (the default body, not the participant) does not
touch the shoes.

**The push** (:func:`push_foot_in`, the same steps as ``shoe_fit.insert_foot``): the participant waits
(reaction + travel time; the arm holds and the shoe swings as MuJoCo integrates it), then aims the toe at
the opening's centre *as the shoe hangs at that moment* plus the placement error, the foot turned to the
shoe's heading; lowers the toe, toe down (pitch ``ENTRY_PITCH_RAD``), through the rim plane; slides it
forward along the insole to the toe box while the heel comes down (the pitch kept under the toe cap);
and finally sets the heel on the insole. The foot is kinematic (mocap): whatever it meets, it pushes.
Outcome: *dropped* if, when the toe reached the insole's height, its centre was not inside the opening's
footprint in the shoe's pose then (the foot met the shoe off its opening); else *on* if the capsule ends
inside the interior (``capsule_inside`` on the final MuJoCo poses), else *not on*. The foot is then
parked again (the worn shoe is not followed further; the next delivery's moves do not meet it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.collision import WORLD_CONTYPE
from dressbot.core.errors import InputError
from dressbot.core.transforms import quat_from_matrix
from dressbot.tasks.shoe.config import AssistConfig, SceneConfig
from dressbot.tasks.shoe.shoe_fit import COMPLIANCE_M, FitOutcome, Shoe, capsule_inside

F64 = NDArray[np.float64]

#: collision bit of the shoes and the participant's foot (our choice; not used by ``core.collision``)
SHOE_CONTYPE = 16
#: each half of the 17 cm ribbon, grasp to rim [m] (seed 002 §II-C6)
RIBBON_HALF_M = 0.085
#: the ribbon as a rope: the limit's constraint time constant [s] and damping ratio (MuJoCo solref; our
#: choice: stiff, critically damped)
RIBBON_SOLREF = (0.005, 1.0)
#: damping of the ribbon's length [N s/m] (our choice, small)
RIBBON_DAMPING_N_S_M = 0.5
#: clog mass [kg] (our choice: a foam clog) and wall / sole thickness [m]
CLOG_MASS_KG = 0.3
WALL_M = 0.006
SOLE_M = 0.015
#: damping of the clog's and the ribbon loop's free motion [N s/m, N m s/rad] (our choice: the ribbon's
#: internal friction and the air). A bifilar suspension has almost no restoring torque in yaw: with 0.01
#: and 0.05 a shoe put back landed twisted by up to 6 and 12 deg and up to 5 cm off its place, and a
#: later one landed on it (a 47 N stop); with 0.2 eight put-backs in a row land within 2.5 cm and 3 deg
FREE_DAMPING = 0.2
#: mass of the ribbon's grasped segment with its marker [kg] (our choice)
RIBBON_SEGMENT_KG = 0.006
#: the grasped middle of the ribbon stands as a loop at least this high above the toe cap [m] (our
#: reading of Fig. 3(b), a handle grasped from above): the closed fingers, whose ends reach 6-8 mm below
#: the gripper tip, then stay above the cap when a shoe is put back (a flat ribbon had them press the cap
#: with 40 N). The loop of each size of clog stands so that its marker is at the scene's
#: ``ribbon_height_m`` above the platform (:data:`MARKER_HEIGHT_M` in the studies), where the Kinect 1
#: recogniser and the configured shoe positions expect it
MIN_LOOP_HEIGHT_M = 0.02
#: marker height above the platform of the hanging clogs [m] (our choice: above the tallest clog's cap,
#: 0.13 m for a 1.95 m participant, plus the loop; the rigid boxes' 0.09 m is lower than any clog)
MARKER_HEIGHT_M = 0.16
#: marker thickness on the loop [m]
MARKER_THICKNESS_M = 0.003
#: the toe enters the opening pointing down at this pitch [rad] (our choice: heel above the heel wall)
ENTRY_PITCH_RAD = math.radians(60.0)
#: the toe starts this far above the rim [m]
ENTRY_CLEARANCE_M = 0.05
#: the ribbon's ends are fixed this far in front of the opening, on the toe cap's side walls [m] (our
#: choice); the grasped segment lies on the cap above them, so a shoe put back lands under it as it was
ANCHOR_FORWARD_M = 0.04
#: mocap foot parked here (world [m]) when not in use
FOOT_PARK_M = (0.0, 0.0, -5.0)
#: the mocap body of the participant's foot in the scene
FOOT_BODY = "participant_foot"
#: durations of the push's three stages [s]: down through the opening, forward to the toe box, heel down
#: (together the 1.5 s push of the participant model)
PUSH_STAGES_S = (0.5, 0.7, 0.3)
#: clog heading on the platform: toe towards -x of the robot frame (towards the robot; the user sits at
#: +x facing -x, so the delivered shoe's opening faces them)
CLOG_YAW_RAD = math.pi


@dataclass(frozen=True)
class ClogBox:
    """One box of the clog: name suffix, centre (3,) and half-sizes (3,) in the clog frame [m]."""

    name: str
    pos: tuple[float, float, float]
    half: tuple[float, float, float]


def clog_boxes(shoe: Shoe) -> list[ClogBox]:
    """The clog's boxes around the interior of ``shoe`` (clog frame = ``shoe_fit``'s shoe frame)."""
    L, W, H, Lo = shoe.length_m, shoe.width_m, shoe.height_m, shoe.opening_length_m
    t = WALL_M
    return [
        ClogBox("sole", (L / 2, 0.0, -SOLE_M / 2), (L / 2 + t, W / 2 + t, SOLE_M / 2)),
        ClogBox("heel", (-t / 2, 0.0, H / 2), (t / 2, W / 2 + t, H / 2)),
        ClogBox("toe", (L + t / 2, 0.0, H / 2), (t / 2, W / 2 + t, H / 2)),
        ClogBox("side_l", (L / 2, W / 2 + t / 2, H / 2), (L / 2 + t, t / 2, H / 2)),
        ClogBox("side_r", (L / 2, -(W / 2 + t / 2), H / 2), (L / 2 + t, t / 2, H / 2)),
        ClogBox("cap", ((Lo + L) / 2, 0.0, H + t / 2), ((L - Lo) / 2 + t, W / 2 + t, t / 2)),
    ]


def ribbon_anchor(shoe: Shoe, side: float) -> F64:
    """Where a ribbon half is fixed (clog frame [m]): the top of a side wall :data:`ANCHOR_FORWARD_M` in
    front of the opening (``side`` +1 left, -1 right)."""
    return np.array([shoe.opening_length_m + ANCHOR_FORWARD_M, side * (shoe.width_m / 2 + WALL_M / 2),
                     shoe.height_m])


def hang_depth_m(shoe: Shoe) -> float:
    """Rim (anchor) depth below the grasped segment when the shoe hangs at rest [m]."""
    a = shoe.width_m / 2 + WALL_M / 2
    if a >= RIBBON_HALF_M:
        raise InputError(f"hanging shoe: the ribbon ({RIBBON_HALF_M} m a half) is shorter than the half-span {a:.3f} m")
    return math.sqrt(RIBBON_HALF_M**2 - a**2)


def _f(v: Any) -> str:
    return " ".join(f"{float(x):.5f}" for x in np.ravel(v))


def hanging_config(config: AssistConfig) -> AssistConfig:
    """``config`` with the markers at :data:`MARKER_HEIGHT_M` above the platform (the scene of the
    hanging clogs: the recogniser, the configured shoe positions and the pointing targets follow it)."""
    return replace(config, scene=replace(config.scene, ribbon_height_m=MARKER_HEIGHT_M))


def loop_height_m(scene: SceneConfig, shoe: Shoe) -> float:
    """Height of the ribbon's loop above the toe cap [m] that puts its marker at ``scene.ribbon_height_m``.

    Raises:
        InputError: the clog is too tall for that marker height (the loop would be under
            :data:`MIN_LOOP_HEIGHT_M`).
    """
    loop = scene.ribbon_height_m - (SOLE_M + shoe.height_m + WALL_M + MARKER_THICKNESS_M)
    if loop < MIN_LOOP_HEIGHT_M - 1e-9:
        raise InputError(f"hanging shoe: a marker at {scene.ribbon_height_m:.3f} m leaves a {loop:.3f} m loop over a "
                         f"{shoe.height_m:.3f} m clog (at least {MIN_LOOP_HEIGHT_M} m); raise the scene's "
                         "ribbon_height_m (hanging_shoe.MARKER_HEIGHT_M)")
    return loop


def _clog_rest_pose(scene: SceneConfig, shoe: Shoe, marker_robot: tuple[float, float, float]) -> tuple[F64, F64]:
    """(clog origin, ribbon segment centre) in the world [m] for the shoe standing on the platform with
    the grasped segment (the loop) standing on its toe cap."""
    h_w = scene.robot_base_z_m + scene.platform_h_m
    R = np.array([[math.cos(CLOG_YAW_RAD), -math.sin(CLOG_YAW_RAD), 0.0],
                  [math.sin(CLOG_YAW_RAD), math.cos(CLOG_YAW_RAD), 0.0], [0.0, 0.0, 1.0]])
    seg_local = np.array([shoe.opening_length_m + ANCHOR_FORWARD_M, 0.0, 0.0])
    origin = np.array([marker_robot[0], marker_robot[1], h_w + SOLE_M]) - R @ seg_local
    origin[2] = h_w + SOLE_M + 1e-4
    seg = origin + R @ np.array([seg_local[0], 0.0, shoe.height_m + WALL_M + loop_height_m(scene, shoe) / 2 + 1e-4])
    return origin, seg


def hanging_shoes_mjcf(scene: SceneConfig, shoe: Shoe, foot_length_m: float, foot_radius_m: float) -> str:
    """A ``<mujoco>`` document: the platform, the four clogs on their ribbons (module docstring) and the
    participant's mocap foot. The clogs are sized by ``shoe``; the foot is the capsule heel->toe of
    ``foot_length_m`` with ``foot_radius_m``."""
    if foot_length_m <= 0 or foot_radius_m <= 0:
        raise InputError("hanging shoe: foot length and radius must be > 0")
    hang_depth_m(shoe)  # the ribbon must be longer than the half-span
    from dressbot.tasks.shoe.scene import paint_rgba

    h_w = scene.robot_base_z_m + scene.platform_h_m
    cx, cy = scene.platform_center_xy_m
    clog_bits = f'contype="{WORLD_CONTYPE | SHOE_CONTYPE}" conaffinity="{WORLD_CONTYPE | SHOE_CONTYPE}"'
    seg_bits = f'contype="{SHOE_CONTYPE}" conaffinity="{SHOE_CONTYPE}"'
    bodies = [
        f'<body name="shoe_platform" pos="{cx:.4f} {cy:.4f} {h_w / 2:.4f}">'
        f'<geom name="shoe_platform" type="box" size="0.17 0.36 {h_w / 2:.4f}" rgba="0.45 0.42 0.40 1"/></body>'
    ]
    tendons = []
    quat = quat_from_matrix(np.array([[math.cos(CLOG_YAW_RAD), -math.sin(CLOG_YAW_RAD), 0.0],
                                      [math.sin(CLOG_YAW_RAD), math.cos(CLOG_YAW_RAD), 0.0], [0.0, 0.0, 1.0]]))
    rw, ml, mw = scene.ribbon_size_m[0] / 2, scene.marker_size_m[1] / 2, scene.marker_size_m[0] / 2
    hl = loop_height_m(scene, shoe) / 2
    com = (shoe.opening_length_m + ANCHOR_FORWARD_M, 0.0, 0.3 * shoe.height_m)
    L, W, H = shoe.length_m, shoe.width_m, shoe.height_m
    inertia = (CLOG_MASS_KG / 12 * (W**2 + H**2), CLOG_MASS_KG / 12 * (L**2 + H**2), CLOG_MASS_KG / 12 * (L**2 + W**2))
    for color, p in scene.shoe_positions().items():
        origin, seg = _clog_rest_pose(scene, shoe, p)
        r, g, b, _ = paint_rgba(color)
        geoms = "".join(f'<geom name="shoe_{color}_{bx.name}" type="box" pos="{_f(bx.pos)}" size="{_f(bx.half)}" '
                        f'rgba="0.18 0.18 0.2 1" {clog_bits} mass="0"/>' for bx in clog_boxes(shoe))
        sites = "".join(f'<site name="shoe_{color}_anchor_{n}" pos="{_f(ribbon_anchor(shoe, s))}" size="0.004" '
                        'group="5"/>' for n, s in (("l", 1.0), ("r", -1.0)))
        bodies.append(
            f'<body name="shoe_{color}_clog" pos="{_f(origin)}" quat="{_f(quat)}">'
            f'<joint name="shoe_{color}_clog_free" type="free" damping="{FREE_DAMPING}"/>'
            f'<inertial pos="{_f(com)}" mass="{CLOG_MASS_KG}" diaginertia="{_f(inertia)}"/>{geoms}{sites}</body>')
        bodies.append(
            f'<body name="shoe_{color}" pos="{_f(seg)}" quat="{_f(quat)}">'
            f'<joint name="shoe_{color}_free" type="free" damping="{FREE_DAMPING}"/>'
            f'<geom name="shoe_{color}_ribbon" type="box" size="{ml:.4f} {rw:.4f} {hl:.4f}" rgba="0.92 0.92 0.9 1" '
            f'mass="{RIBBON_SEGMENT_KG * 0.8:.5f}" {seg_bits}/>'
            f'<geom name="shoe_{color}_marker" type="box" size="{ml:.4f} {mw:.4f} {MARKER_THICKNESS_M / 2}" '
            f'pos="0 0 {hl + MARKER_THICKNESS_M / 2:.4f}" rgba="{r:.4f} {g:.4f} {b:.4f} 1" '
            f'mass="{RIBBON_SEGMENT_KG * 0.2:.5f}" {seg_bits}/>'
            f'<site name="shoe_{color}_grasp" pos="0 0 {hl + MARKER_THICKNESS_M:.4f}" size="0.005" group="5"/>'
            f'<site name="shoe_{color}_ribbon_mid" pos="0 0 {-hl:.4f}" size="0.003" group="5"/></body>')
        for n in ("l", "r"):
            tendons.append(
                f'<spatial name="shoe_{color}_ribbon_{n}" limited="true" range="0 {RIBBON_HALF_M}" '
                f'solreflimit="{_f(RIBBON_SOLREF)}" damping="{RIBBON_DAMPING_N_S_M}" width="0.004" '
                f'rgba="0.92 0.92 0.9 1"><site site="shoe_{color}_ribbon_mid"/><site site="shoe_{color}_anchor_{n}"/>'
                f'</spatial>')
    bodies.append(
        f'<body name="{FOOT_BODY}" mocap="true" pos="{_f(FOOT_PARK_M)}">'
        f'<geom name="participant_foot" type="capsule" fromto="0 0 0 {foot_length_m:.5f} 0 0" '
        f'size="{foot_radius_m:.5f}" rgba="0.85 0.7 0.6 1" {seg_bits}/></body>')
    return ('<mujoco model="hanging_shoes"><compiler angle="radian" autolimits="true"/>'
            f'<worldbody>{"".join(bodies)}</worldbody><tendon>{"".join(tendons)}</tendon></mujoco>')


def _body_pose(world: Any, name: str) -> tuple[F64, F64]:
    try:
        pose = world.body_pose(name)
    except KeyError:
        raise InputError(f"hanging shoe: no body {name!r} in the scene") from None
    return pose.p, pose.R


def clog_pose(world: Any, color: str) -> tuple[F64, F64]:
    """(origin (3,), R (3, 3)) of the clog of ``color`` in the world (simulator truth)."""
    return _body_pose(world, f"shoe_{color}_clog")


def _rot_y(a: float) -> F64:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def foot_keyframes(shoe: Shoe, foot_length_m: float, foot_radius_m: float,
                   aim_xy_m: tuple[float, float]) -> list[tuple[F64, float]]:
    """The toe's path in the shoe frame as it was when the push began: (toe position (3,), pitch [rad])
    at the ends of the start and of each stage (module docstring). Pitch > 0: toe down, heel up."""
    L, H, Lo = shoe.length_m, shoe.height_m, shoe.opening_length_m
    x0, y0 = aim_xy_m
    r = foot_radius_m
    start = (np.array([x0, y0, H + ENTRY_CLEARANCE_M + r]), ENTRY_PITCH_RAD)
    down = (np.array([x0, y0, r]), ENTRY_PITCH_RAD)
    toe_x = L - r
    # under the toe cap the foot's top (the capsule's line + r) must stay below the cap: pitch at the
    # toe box from the cap's rear edge, (toe_x - Lo) tan(p) <= H - 2 r
    p_box = math.atan2(max(H - 2 * r, 0.0), max(toe_x - Lo, 1e-6))
    forward = (np.array([toe_x, y0, r]), min(ENTRY_PITCH_RAD, p_box))
    heel_down = (np.array([toe_x, y0, r]), 0.0)
    return [start, down, forward, heel_down]


def _foot_pose(origin: F64, R: F64, toe_shoe: F64, pitch: float, foot_length_m: float) -> tuple[F64, F64]:
    """World pose of the mocap foot (heel at its origin, toe along +x) for a toe point and pitch given in
    the shoe frame (origin, R)."""
    R_foot = R @ _rot_y(pitch)  # foot x axis: heel->toe, pitched toe-down about the shoe's y
    toe_w = origin + R @ toe_shoe
    heel_w = toe_w - R_foot[:, 0] * foot_length_m
    return heel_w, R_foot


def push_foot_in(robot: Any, color: str, shoe: Shoe, foot_length_m: float, foot_radius_m: float,
                 error_xy_m: tuple[float, float], wait_s: float = 0.0) -> FitOutcome:
    """The participant's push into the shoe of ``color`` that the MuJoCo WAM ``robot`` holds by its ribbon
    (module docstring): wait ``wait_s`` with the arm holding, then the three stages of
    :data:`PUSH_STAGES_S`, stepping the robot (the foot is a mocap body). Returns the outcome.

    The participant aims at what they see (the shoe's pose at the start of the push); the outcome uses
    the simulator's poses (truth for scoring), read through the same geometric test as ``shoe_fit``.
    """
    world = robot.sim.world
    try:
        world.mocap_pose(FOOT_BODY)
    except InputError:
        raise InputError("hanging shoe: the scene has no participant foot") from None
    dt = robot.control_period_s
    for _ in range(int(round(max(0.0, wait_s) / dt))):
        robot.step()
    origin, R = clog_pose(world, color)
    R = _heading_frame(R)
    aim = (shoe.opening_length_m / 2 + error_xy_m[0], error_xy_m[1])
    keys = foot_keyframes(shoe, foot_length_m, foot_radius_m, aim)
    through: bool | None = None
    for stage, (k0, k1) in enumerate(zip(keys[:-1], keys[1:], strict=True)):
        n = max(1, int(round(PUSH_STAGES_S[stage] / dt)))
        for i in range(1, n + 1):
            s = i / n
            s = s * s * (3 - 2 * s)  # smooth start and stop
            toe = (1 - s) * k0[0] + s * k1[0]
            pitch = (1 - s) * k0[1] + s * k1[1]
            heel_w, R_foot = _foot_pose(origin, R, toe, pitch, foot_length_m)
            world.set_mocap_pose(FOOT_BODY, heel_w, R_foot)
            robot.step()
        if stage == 0:  # the toe is at the insole's height: did it go through the opening?
            o_now, R_now = clog_pose(world, color)
            toe_now = R_now.T @ (_foot_toe(world, foot_length_m) - o_now)
            through = bool(0.0 <= toe_now[0] <= shoe.opening_length_m and abs(toe_now[1]) <= shoe.width_m / 2
                           and toe_now[2] < shoe.height_m)
    o_end, R_end = clog_pose(world, color)
    toe_w = _foot_toe(world, foot_length_m)
    heel_w = world.mocap_pose(FOOT_BODY).p
    heel, toe = R_end.T @ (heel_w - o_end), R_end.T @ (toe_w - o_end)
    park_foot(world)  # scored; the foot leaves the scene so the next delivery's moves do not meet it
    if not through:
        return FitOutcome.DROPPED
    return FitOutcome.ON if capsule_inside(heel, toe, foot_radius_m, shoe, COMPLIANCE_M) else FitOutcome.NOT_ON


def park_foot(world: Any) -> None:
    """The participant's foot back below the floor (after a push; a world reset also parks it)."""
    try:
        world.set_mocap_pose(FOOT_BODY, FOOT_PARK_M, np.eye(3))
    except InputError:
        return  # a scene without the participant's foot: nothing to park


def _foot_toe(world: Any, foot_length_m: float) -> F64:
    foot = world.mocap_pose(FOOT_BODY)
    return foot.p + foot.R[:, 0] * foot_length_m


def _heading_frame(R: F64) -> F64:
    """The shoe's frame with its pitch and roll removed (the participant aims along the heading on the
    horizontal, the foot level across)."""
    x = R[:, 0].copy()
    x[2] = 0.0
    n = float(np.linalg.norm(x))
    if n < 1e-9:
        return R
    x /= n
    z = np.array([0.0, 0.0, 1.0])
    return np.column_stack([x, np.cross(z, x), z])


__all__ = ["CLOG_MASS_KG", "MARKER_HEIGHT_M", "RIBBON_HALF_M", "SHOE_CONTYPE", "ClogBox", "clog_boxes", "clog_pose",
           "foot_keyframes", "hang_depth_m", "hanging_config", "hanging_shoes_mjcf", "loop_height_m", "park_foot",
           "push_foot_in", "ribbon_anchor"]

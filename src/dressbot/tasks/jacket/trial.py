"""One end-to-end personalised jacket-dressing trial on Baxter (seed 003, §III-C, §IV-B).

0. Scene (:mod:`~dressbot.tasks.jacket.scene`): the user (``dressbot.humans.UpperBody``) sits with their
   back to Baxter; the jacket (:class:`~dressbot.garments.jacket.JacketGarment`) is registered with the
   world and held by both closed grippers. ``--robot sim`` or ``kinematic``: the same code below.
1. Perception (:mod:`~dressbot.tasks.jacket.start_pose`): the head camera renders one depth frame; the
   forest estimates the eight joints (robot frame) once, before the arms occlude the camera.
2. Plan (:mod:`~dressbot.tasks.jacket.plan`): the user's right-hand movement model (Figueiredo-Jain GMM
   of the user's recorded Motions A-D, from the profile) and the mode choose the step-2 goal (eqs.
   (3)-(4)); Table I gives all goals.
3. Each step (:mod:`~dressbot.tasks.jacket.arm_motion`, :mod:`~dressbot.tasks.jacket.execute`): IK for
   both grippers, an order of moves that keeps the arms apart, then 3 s minimum-jerk joint moves over
   the robot protocol. The safety monitor's force limit (15 N on the estimated end-effector wrench) stops
   the robot when the armhole is caught.
4. The user (:mod:`~dressbot.tasks.jacket.user`): after step 2 they reach into the right armhole within
   their real joint ranges; the garment decides whether the hand is in and then slides the armhole along
   hand, forearm and upper arm with the right gripper (steps 3-5), its force acting on the gripper; after
   step 6 the user pulls the left arm back into the left armhole.

``--robot ros`` (:mod:`~dressbot.tasks.jacket.remote`): the served simulator runs steps 0 and 4 (the scene
and the simulated user, cued by the controller after steps 2 and 6) and the garment; this process runs
1-3 over the robot protocol, the head camera's topics and the served evaluation state.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from dressbot.control.ik import IKConfig
from dressbot.core.errors import DressbotError, SafetyStop
from dressbot.experiments.runner import TrialResult
from dressbot.garments.jacket import JacketGarment, JacketParams, armhole_centre
from dressbot.humans import UpperBody
from dressbot.sim.arm_geometry import ArmLinkDistance
from dressbot.sim.interfaces import Robot
from dressbot.tasks.jacket.arm_motion import UserClearance, plan_step_motion, step_goals, to_robot
from dressbot.tasks.jacket.effort import arm_effort
from dressbot.tasks.jacket.execute import MoveWatch, execute_schedule
from dressbot.tasks.jacket.plan import ALONG_ARM_STEPS, JacketPlan, PlanConfig, plan_table1
from dressbot.tasks.jacket.scene import JacketScene, build_scene, set_up_arms
from dressbot.tasks.jacket.start_pose import check_right_hand, estimate_start_joints
from dressbot.tasks.jacket.topview import (
    DEFAULT_BODY_SIZE,
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    topview_user,
)
from dressbot.tasks.jacket.trial_log import TrialLog
from dressbot.tasks.jacket.user import SimulatedUser, arm_chain, relaxed_pose
from dressbot.tasks.remote import ROS

F64 = NDArray[np.float64]

#: the seed-003 arm-distance check runs from the upper elbow outwards (the shoulders barely move)
ARM_DISTANCE_FIRST_LINK = 2


@dataclass(frozen=True)
class TrialConfig:
    """Parameters of one trial.

    Attributes:
        mode: step-2 placement, ``personalised`` / ``rehabilitation`` / ``naive``.
        right_limitation: the user's true right-arm limitation level in [0, 1].
        body_size: ``dressbot.humans`` body size preset.
        friction_range: mu drawn uniformly per trial (fabric on clothing, GARMENTS.md).
        start_jitter_deg: spread of the user's start posture around a relaxed pose [deg].
        control_period_s: the robot's control period [s].
        oracle_labels: ablation: joints from the true part labels of the start frame instead of the
            forest's (same centroid-and-depth extraction), to separate perception errors from the rest.
        force_limit_n: the safety monitor's end-effector force limit [N]: the robot stops when the
            estimated force passes it (the armhole is caught). Seed 003 gives none; 15 N is this
            project's choice (the jacket's ``caught_force_n``).
        robot: backend, ``"sim"`` (MuJoCo Baxter) or ``"kinematic"``.
        plan: Table I parameters.
        jacket: jacket mechanics (friction overridden by the per-trial draw).
    """

    mode: str = "personalised"
    right_limitation: float = 0.5
    body_size: str = DEFAULT_BODY_SIZE
    friction_range: tuple[float, float] = (0.3, 0.6)
    start_jitter_deg: float = 8.0
    control_period_s: float = 0.02
    oracle_labels: bool = False
    force_limit_n: float = 15.0
    robot: str = "sim"
    plan: PlanConfig = field(default_factory=PlanConfig)
    jacket: JacketParams = field(default_factory=JacketParams)


@dataclass
class TrialSetup:
    """The scene of one trial (:func:`set_up_trial`): the draws, the robot, the user and, after
    :meth:`hand_over`, the jacket held by both grippers.

    Attributes:
        seed: the trial seed.
        cfg: the trial parameters.
        body: the user's body (size, limitation).
        q_user: the user's start posture [rad].
        mu: the trial's fabric friction coefficient.
        camera: the head camera's configuration.
        scene: the robot and the camera.
        log: the trial's events and metrics.
        user: the simulated user (after :meth:`hand_over`).
        garment: the jacket (after :meth:`hand_over`; read for evaluation only).
    """

    seed: int
    cfg: TrialConfig
    body: UpperBody
    q_user: F64
    mu: float
    camera: TopViewCameraConfig
    scene: JacketScene
    log: TrialLog
    user: SimulatedUser | None = None
    garment: JacketGarment | None = None
    #: ``--robot ros``: the remote robot (:class:`~dressbot.tasks.remote.RemoteRig`); the served simulator
    #: owns the user and the jacket, ``user`` and ``garment`` stay None
    rig: Any = None

    @property
    def robot(self) -> Robot:
        return self.scene.robot

    @property
    def jacket_params(self) -> JacketParams:
        """The jacket's mechanics in this trial (the friction draw)."""
        return dataclasses.replace(self.cfg.jacket, friction_coefficient=self.mu)

    def hand_over(self) -> None:
        """Both arms at the start pose with the grippers closed on the jacket; the user sits in the scene;
        the jacket is registered with the world (``--robot ros``: the server did it)."""
        if self.rig is not None:
            return
        set_up_arms(self.robot)
        self.user = SimulatedUser(self.body, self.q_user, self.robot.base_pose(), self.robot.sim)
        self.garment = JacketGarment(self.jacket_params, self.user)
        self.robot.sim.add_garment(self.garment)

    def person(self) -> UserCues:
        """The user's two reactions: the simulated user here, or the served one (``--robot ros``)."""
        if self.rig is not None:
            from dressbot.tasks.jacket.remote import ServedUser

            return ServedUser(self.rig, self.log)
        assert self.user is not None and self.garment is not None, "hand_over() first"
        return LocalUser(self.user, self.garment, self.log)

    def garment_state(self) -> dict[str, Any]:
        """The jacket's truth now (:func:`garment_record`; ``--robot ros``: the served evaluation state, {}
        on a real robot): scoring and records, not sensing."""
        if self.rig is not None:
            from dressbot.tasks.jacket.remote import served_garment_record

            return served_garment_record(self.rig)
        return garment_record(self.garment)

    def close(self) -> None:
        """Hold the arms, disconnect (``--robot ros``) or close the robot."""
        if self.rig is not None:
            self.rig.close()
        else:
            self.robot.close()


def set_up_trial(seed: int, cfg: TrialConfig) -> TrialSetup:
    """The draws of ``seed`` (start posture, friction) and the scene; the caller then puts the jacket in
    the grippers (:meth:`TrialSetup.hand_over`) and closes the robot at the end (``trial.robot.close()``)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 31]))
    body = topview_user(cfg.body_size, cfg.right_limitation)
    q_user = relaxed_pose(body, rng, cfg.start_jitter_deg)
    mu = float(rng.uniform(*cfg.friction_range))
    camera = TopViewCameraConfig()
    rig = None
    if cfg.robot == ROS:  # the served simulator builds the scene with set_up_trial and hand_over
        from dressbot.tasks.jacket.remote import connect_jacket

        rig, scene = connect_jacket(seed, cfg)
    else:
        scene = build_scene(cfg.robot, body, camera, seed, cfg.control_period_s, cfg.force_limit_n)
    log = TrialLog(scene.robot, {"mode": cfg.mode, "right_limitation": cfg.right_limitation, "mu": mu,
                                 "robot": cfg.robot})
    return TrialSetup(seed, cfg, body, q_user, mu, camera, scene, log, rig=rig)


def run_controller(trial: TrialSetup, robot: Robot, estimator_forest: Any, hand_weights: F64 | None,
                   hand_means: F64 | None) -> bool:
    """Seed 003's system on ``robot`` (the trial's robot or a proxy of it): the one pose estimate, Table I's
    plan in the trial's mode and the six steps with the user's reaches. Returns whether the left arm is in
    its armhole; a safety stop or an error ends it with the exception."""
    cfg, log, body, q_user = trial.cfg, trial.log, trial.body, trial.q_user
    person = trial.person()
    # 1. the one pose estimate (oracle ablation: the renderer's true labels of the start frame)
    true_labels = (TopViewRenderer(trial.camera).render(body_geometry(body, q_user[None]), noise=False).label
                   if cfg.oracle_labels else None)
    if true_labels is not None:
        log.oracle_read("true_part_labels")
    joints = estimate_start_joints(trial.scene.camera, robot.base_pose(), estimator_forest, trial.camera,
                                   cfg.body_size, true_labels)
    checked = check_right_hand(joints, cfg.body_size)
    if checked.replaced:  # not this user's right hand: continued from the arm instead (start_pose)
        log.event("hand_estimate_replaced", f"{checked.hand_forearm_m:.2f} m from the forearm")
        joints = checked.joints
    log.metrics["hand_estimate_replaced"] = checked.replaced
    log.pose_errors(joints, body.part_centres(q_user[None])[0])
    # 2. Table I
    mode = cfg.mode
    if mode != "naive" and (hand_weights is None or hand_means is None):
        # no movement model in the profile (the hand was seen too rarely): place at the hand
        log.event("no_user_model", "naive placement instead")
        log.metrics["fallback_naive"] = True
        mode = "naive"
    plan = plan_table1(joints, hand_weights, hand_means, mode, cfg.plan)
    log.plan(plan, body.part_centres(q_user[None])[0])
    # 3.-4. the six steps
    return _dress(robot, plan, person, body, trial.jacket_params, cfg, log)


def evaluate_trial(trial: TrialSetup, left_ok: bool) -> TrialResult:
    """The result of a trial whose controller ended: a success when the right armhole reached the shoulder
    and the left arm is in its armhole."""
    state = trial.garment_state()
    trial.log.metrics.update(state)
    return trial.log.result(bool(state.get("right_done", False) and left_ok), left_ok)


def failed_trial(trial: TrialSetup, exc: DressbotError) -> TrialResult:
    """The result of a trial a safety stop or an error ended."""
    log = trial.log
    if isinstance(exc, SafetyStop):
        log.metrics.update(failure=exc.reason)
        log.metrics.update(trial.garment_state())
        return log.failure("safety_stop", str(exc))
    log.metrics.update(failure=type(exc).__name__)
    log.metrics.update(trial.garment_state())
    return log.failure("error", str(exc))


def dressed(garment: JacketGarment) -> bool:
    """Seed 003's success criterion on the garment's state now: the right armhole at the shoulder end of
    the upper arm and the left arm in its armhole."""
    return bool(garment.right.done and garment.armhole_on_arm("left"))


def run_trial(seed: int, cfg: TrialConfig, estimator_forest: Any, hand_weights: F64 | None,
              hand_means: F64 | None) -> TrialResult:
    """Run one trial (:func:`set_up_trial`, :func:`run_controller`, :func:`evaluate_trial`); the result's
    metrics hold what the bench aggregates.

    Args:
        seed: trial seed (start posture, friction, sensor noise).
        cfg: trial parameters.
        estimator_forest: trained body-part forest.
        hand_weights, hand_means: right-hand movement model (robot frame) from the user's profile.
    """
    trial = set_up_trial(seed, cfg)
    try:
        trial.hand_over()
        left_ok = run_controller(trial, trial.robot, estimator_forest, hand_weights, hand_means)
        return evaluate_trial(trial, left_ok)
    except DressbotError as exc:  # SafetyStop is one
        return failed_trial(trial, exc)
    finally:
        trial.close()


def _record_effort(log: TrialLog, user: SimulatedUser, q_before: F64, residual_m: float,
                   armhole_radius_m: float) -> None:
    """The user's effort of holding the step-2 reach (and before it) and the reach margins
    (:mod:`~dressbot.tasks.jacket.effort`): ``effort``, ``effort_range``, ``effort_gravity``,
    ``effort_start``, ``reach_range_margin_deg`` (joint distance to a limit) and
    ``reach_clearance_margin_m`` (the ring's clearance minus the remaining hand distance: > 0, the hand
    is in with that much to spare)."""
    after, before = arm_effort(user.body, user.q, "right"), arm_effort(user.body, q_before, "right")
    hand_radius_m = arm_chain(user.body, user.q, "right")[0].radius_m
    log.metrics.update(effort=after.effort, effort_range=after.range_proximity, effort_gravity=after.gravity_torque,
                       effort_start=before.effort, reach_range_margin_deg=after.range_margin_deg,
                       reach_clearance_margin_m=armhole_radius_m - hand_radius_m - residual_m)


def garment_record(garment: JacketGarment | None) -> dict[str, Any]:
    """The garment's truth now (success criteria and records, not sensing); {} without a garment."""
    if garment is None:
        return {}
    st = garment.right
    return {"right_done": bool(st.done), "right_segment": st.segment, "slid_off": bool(st.slid_off),
            "garment_caught": bool(st.caught), "true_peak_force_n": float(st.peak_force_n)}


class UserCues(Protocol):
    """The user's two reactions in seed 003's protocol, cued by the controller (recorded in the log)."""

    def reaches_right(self) -> bool:
        """After step 2: reach into the right armhole; whether the hand is in."""
        ...

    def reaches_left(self) -> bool:
        """After step 6: pull the left arm back into the left armhole; whether it is in."""
        ...

    def joint_positions(self) -> F64:
        """The user's joint vector now (n_joints,) [rad]: simulator truth, read only to keep the arm
        motions clear of the user's body (``arm_motion.UserClearance``), an oracle read that the trial
        record counts (``oracle_reads["user_pose_for_clearance"]``, one per step; a real system would
        plan against the pose estimate: docs/jacket.md)."""
        ...


class LocalUser:
    """The simulated user of this process (:func:`user_reaches_right`, :func:`user_reaches_left`)."""

    def __init__(self, user: SimulatedUser, garment: JacketGarment, log: TrialLog) -> None:
        self.user, self.garment, self.log = user, garment, log

    def reaches_right(self) -> bool:
        return user_reaches_right(self.user, self.garment, self.log)

    def reaches_left(self) -> bool:
        return user_reaches_left(self.user, self.garment, self.log)

    def joint_positions(self) -> F64:
        return np.asarray(self.user.q, dtype=float)


def _dress(robot: Robot, plan: JacketPlan, person: UserCues, body: UpperBody, jacket: JacketParams,
           cfg: TrialConfig, log: TrialLog) -> bool:
    """Execute the six steps of ``plan``; the user acts after steps 2 and 6. Returns whether the left arm
    is in its armhole (False if the trial ended early)."""
    links = ArmLinkDistance("baxter", first_link=ARM_DISTANCE_FIRST_LINK)
    user_links = ArmLinkDistance("baxter")  # every link, for the clearance from the user
    watch = MoveWatch(robot, links)
    log.watch = watch
    ik_cfg = IKConfig()

    def distance(ql: F64, qr: F64) -> float:
        return links.distance({"left": ql, "right": qr})

    left_ok = False
    for step in plan.steps:
        log.metrics["last_step"] = step.step
        goals = step_goals(robot, step, ik_cfg)
        for name in goals.position_only:
            log.event("ik_position_only", f"step {step.step} {name}")
        log.oracle_read("user_pose_for_clearance")  # the true pose, not the start estimate (docs/jacket.md)
        clearance = UserClearance(user_links, body, person.joint_positions())
        along = ("right",) if step.step in ALONG_ARM_STEPS else ()  # it pulls the armhole along the arm
        motion = plan_step_motion(robot, plan, step, goals, distance, cfg.plan.min_arm_distance_m, ik_cfg, clearance,
                                  along)
        for d in motion.rejected_m:
            log.event("min_distance_adjust", f"step {step.step}: {d:.3f} m")
        log.metrics["planned_min_arm_distance_m"] = min(log.metrics.get("planned_min_arm_distance_m", math.inf),
                                                        motion.path_min_distance_m)
        if motion.via:  # first above the goal, clear of the user (issue 12)
            log.event("via_above_goal", f"step {step.step}: {', '.join(motion.via[0])} via {len(motion.via)} "
                                        f"point(s); planned gap {motion.user_gap_m * 1000:.0f} mm")
            for via in motion.via:
                execute_schedule(robot, via, [tuple(via)], cfg.plan.move_time_s, watch)
        log.metrics["planned_min_user_gap_m"] = min(log.metrics.get("planned_min_user_gap_m", math.inf),
                                                    motion.user_gap_m)
        execute_schedule(robot, motion.goals, motion.schedule, cfg.plan.move_time_s, watch)
        log.gripper_goal_errors(step)
        if step.step == 2:
            # the robot's own estimate of where it holds the armhole (its tip pose and the nominal drop)
            ring = armhole_centre(to_robot(robot, robot.arm("right").tip_pose().p), jacket)
            log.metrics["ring_placement_error_m"] = float(np.linalg.norm(ring - plan.armhole_target))
            if not person.reaches_right():  # the user tells the robot the hand is not in
                break
        if step.step == 6:
            left_ok = person.reaches_left()
    return left_ok


def user_reaches_right(user: SimulatedUser, garment: JacketGarment, log: TrialLog) -> bool:
    """After step 2: the user reaches into the right armhole within the real joint ranges (recorded in
    ``log``); returns whether the hand is in."""
    q_before = user.q.copy()
    before = user.body.joint_positions(q_before)
    reach = user.reach(garment.ring_centre("right"), "right")
    after = user.body.joint_positions(user.q)
    # how far the reach moved the arm (records, not sensing): seed 003 plans steps 3-5 on the start pose
    moved = {k: float(np.linalg.norm(after[f"right_{k}"] - before[f"right_{k}"])) for k in ("elbow", "wrist")}
    log.metrics.update(reach_residual_m=reach.residual_m, reach_joint_travel_rad=reach.joint_travel_rad,
                       reach_range_used=reach.range_used, reach_elbow_move_m=moved["elbow"],
                       reach_wrist_move_m=moved["wrist"],
                       reach_elbow_drop_m=float(before["right_elbow"][2] - after["right_elbow"][2]))
    _record_effort(log, user, q_before, reach.residual_m, garment.params.armhole_radius_m)
    if not garment.armhole_on_arm("right"):
        log.event("armhole_out_of_reach", f"{reach.residual_m * 1000:.0f} mm")
        return False
    log.event("hand_in_armhole", f"{reach.residual_m * 1000:.0f} mm")
    return True


def user_reaches_left(user: SimulatedUser, garment: JacketGarment, log: TrialLog) -> bool:
    """After step 6: the user pulls the left arm back into the left armhole (recorded in ``log``); returns
    whether it is in."""
    ring_l = garment.ring_centre("left")
    reach_l = user.reach(ring_l, "left", with_part="upper_arm")
    log.metrics["left_reach_residual_m"] = reach_l.residual_m
    shoulder = user.body.joint_positions(user.q)["left_shoulder"]
    log.metrics["left_ring_from_shoulder_m"] = (user.to_robot(ring_l) - shoulder).round(3).tolist()
    left_ok = garment.armhole_on_arm("left")
    log.event("left_arm_in" if left_ok else "left_arm_missed", f"{reach_l.residual_m * 1000:.0f} mm")
    return left_ok

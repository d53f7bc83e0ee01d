"""One end-to-end personalised jacket-dressing trial on the simulated Baxter (seed 003, §III-C, §IV-B).

1. The user (``dressbot.humans.UpperBody``, posed in the MuJoCo scene) sits with their back to Baxter; the head camera
   renders one depth frame; the forest estimates the eight joints (robot frame).  The arms occlude the
   camera afterwards, so this is the only estimate (the paper's assumption).
2. The user's right-hand movement model (Figueiredo-Jain GMM of a Motion A session, from the profile)
   and the mode choose the step-2 goal (eqs. (3)-(4)); Table I gives all goals.
3. Each step: IK for both grippers (gripper pointing down; position-only if that fails), a minimum
   distance between the two arms enforced on the planned joint path (the left goal moves away until it
   holds), then a 3 s minimum-jerk joint move through the safety monitor.
4. Jacket: after step 2 the user reaches into the right armhole within their real joint ranges; in
   steps 3-5 the armhole slides along hand, forearm and upper arm with the right gripper (the garment
   force goes back to the gripper); in step 6 the user pulls the left arm back into the left armhole.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from dressbot.control.trajectory import minimum_jerk as _min_jerk
from dressbot.core.errors import DressbotError, SafetyStop
from dressbot.core.geometry import BodyCapsule
from dressbot.core.geometry import segment_distance as _segment_distance
from dressbot.experiments.runner import TrialResult
from dressbot.garments.jacket import ArmholeState, JacketParams, advance_armhole, armhole_centre
from dressbot.humans import UpperBody
from dressbot.humans.arm import hand_radius_m
from dressbot.perception.body_parts import UpperBodyPoseEstimator
from dressbot.perception.topview_data import (
    DEFAULT_BODY_SIZE,
    TopViewCameraConfig,
    TopViewRenderer,
    body_geometry,
    topview_user,
)
from dressbot.tasks.jacket.plan import JacketPlan, PlanConfig, plan_table1

log = logging.getLogger(__name__)

F64 = NDArray[np.float64]

BASE_HEIGHT_M = 0.93
#: Baxter arm start pose (out of the head camera's view: arms lowered beside the torso)
START_Q = {"left": (0.9, 0.9, 0.0, 0.3, 0.0, 0.4, 0.0), "right": (-0.9, 0.9, 0.0, 0.3, 0.0, 0.4, 0.0)}
ARM_LINKS = ("s0", "s1", "e0", "e1", "w0", "w1", "w2")


@dataclass(frozen=True)
class TrialConfig:
    """Parameters of one trial.

    Attributes:
        mode: step-2 placement, ``personalised`` / ``rehabilitation`` / ``naive``.
        right_limitation: the user's true right-arm limitation level in [0, 1].
        body_size: ``dressbot.humans`` body size preset.
        friction_range: mu drawn uniformly per trial (fabric on clothing, GARMENTS.md).
        start_jitter_deg: spread of the user's start posture around a relaxed pose [deg].
        control_period_s: control period of the joint moves [s].
        oracle_labels: ablation: joints from the true part labels of the start frame instead of the
            forest's (same centroid-and-depth extraction), to separate perception errors from the rest.
        tracking_gain_per_s: proportional gain of the joint tracking on top of the min-jerk feed-forward [1/s].
        settle_time_s: after each 3 s move, keep tracking the goal this long at most (until within 0.01 rad);
            the joint velocity limits of the safety monitor can make a move lag [s].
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
    tracking_gain_per_s: float = 5.0
    settle_time_s: float = 2.0
    plan: PlanConfig = field(default_factory=PlanConfig)
    jacket: JacketParams = field(default_factory=JacketParams)


def relaxed_pose(body: UpperBody, rng: np.random.Generator, jitter_deg: float) -> F64:
    """Start posture (n_joints,) [rad]: arms raised forward and out, hands in the head camera's view
    (four arm angles: elevation 55, horizontal 40, elbow 25 deg), plus jitter on every joint; clipped
    to the user's ranges."""
    arm = np.radians([55.0, 40.0, 0.0, 25.0])
    q = body.q_from_arm_angles(arm, arm) + rng.normal(0, math.radians(jitter_deg), body.n_joints)
    return body.clip_q(q)


def user_mjcf(body: UpperBody) -> str:
    """MJCF of the user (``body.mjcf``, visual geoms) in the world frame of the scene (the robot base at
    z = 0.93 m; ``body`` is placed in the robot frame); pose it with ``world.set_joint_positions``."""
    return (f'<body name="jacket_user" pos="0 0 {BASE_HEIGHT_M}">' + body.mjcf(collisions=False)
            + "</body>")


def arm_chain(body: UpperBody, q: F64, side: str = "right") -> list[BodyCapsule]:
    """Hand, forearm, upper arm capsules (base towards the shoulder, tip towards the fingers) [m], robot
    frame: ``UpperBody.arm_capsules``."""
    caps = body.arm_capsules(side, q)
    return [caps["hand"], caps["forearm"], caps["upper_arm"]]


class ReachResult(dict):  # type: ignore[type-arg,unused-ignore]
    """``{"q": (n_joints,), "residual_m": float, "joint_travel_rad": float, "range_used": float}``."""


def user_reach(body: UpperBody, q: F64, target: F64, side: str = "right",
               with_part: str = "hand") -> ReachResult:
    """The user moves one arm so that ``with_part`` comes to ``target``, within the body's joint ranges.

    ``with_part="hand"``: the hand's centre (mid wrist-fingertip) goes to the target (reaching into the
    right armhole).  ``"upper_arm"``: the upper arm's point 35 % of the way from the shoulder to the elbow
    (where an armhole sits, near the armpit) goes to the target (pulling the left arm back into the left
    armhole).  Minimises distance^2 + 1e-3 |q - q0|^2 over that arm's joints (L-BFGS-B, the
    ``UpperBody``'s (narrowed) joint ranges as bounds; a healthy shoulder extends up to 60 deg).
    """
    cols = [i for i, name in enumerate(body.joint_names) if name.startswith(f"{side}_")]
    lo_hi = body.joint_ranges()[cols]
    q0 = q.copy()

    def hand(qa: F64) -> F64:
        qq = q0.copy()
        qq[cols] = qa
        pts = body.points(qq)
        if with_part == "hand":
            out: F64 = 0.5 * (pts[f"{side}_wrist"] + pts[f"{side}_fingertip"])
            return out
        a, b = pts[f"{side}_shoulder"], pts[f"{side}_elbow"]
        out = a + 0.35 * (b - a)  # where an armhole sits on the upper arm, near the armpit
        return out

    def cost(qa: F64) -> float:
        d = hand(qa) - target
        return float(d @ d + 1e-3 * np.sum((qa - q0[cols]) ** 2))

    res = minimize(cost, np.clip(q0[cols], lo_hi[:, 0], lo_hi[:, 1]), method="L-BFGS-B",
                   bounds=[tuple(b) for b in lo_hi], options={"maxiter": 200})
    qn = q0.copy()
    qn[cols] = res.x
    span = lo_hi[:, 1] - lo_hi[:, 0]
    used = float(np.max(np.abs(res.x - lo_hi[:, 0]) / np.maximum(span, 1e-9)))
    return ReachResult(q=qn, residual_m=float(np.linalg.norm(hand(res.x) - target)),
                       joint_travel_rad=float(np.linalg.norm(res.x - q0[cols])), range_used=used)


class _ArmGeometry:
    """Link polylines of both Baxter arms for a joint configuration (scratch MjData of the world model)."""

    def __init__(self, world: Any) -> None:
        import mujoco

        self._mj = mujoco
        self.model = world.model
        self.data = mujoco.MjData(world.model)
        self.bodies = {a: [self.model.body(f"{a}_{j}_link").id for j in ARM_LINKS]
                       + [self.model.body(f"{a}_hand").id, self.model.body(f"{a}_gripper_tip").id]
                       for a in ("left", "right")}
        self.qadr = {a: [self.model.jnt_qposadr[self.model.joint(f"{a}_{j}").id] for j in ARM_LINKS]
                     for a in ("left", "right")}

    def distance(self, q_left: F64, q_right: F64) -> float:
        self.data.qpos[self.qadr["left"]] = q_left
        self.data.qpos[self.qadr["right"]] = q_right
        self._mj.mj_kinematics(self.model, self.data)
        L = self.data.xpos[self.bodies["left"]][2:]  # from the upper elbow outwards (shoulders are fixed)
        R = self.data.xpos[self.bodies["right"]][2:]
        return min(_segment_distance(L[i], L[i + 1], R[j], R[j + 1])
                   for i in range(len(L) - 1) for j in range(len(R) - 1))


def _ik(name: str, p: F64, R: F64 | None, q_init: dict[str, F64], config: Any) -> Any:
    """``control.ik.solve_ik`` for Baxter; a QP failure inside mink counts as not converged."""
    from dressbot.control.ik import IKResult, solve_ik

    try:
        return solve_ik("baxter", name, p, R, q_init=dict(q_init), config=config)
    except Exception as exc:  # mink raises NoSolutionFound from the QP solver
        log.debug("IK %s -> %s failed: %s", name, p, exc)
        return IKResult(q_init[name], False, math.inf, math.inf, 0)


def _safe_schedule(geo: _ArmGeometry, q_cur: dict[str, F64], ql: F64, qr: F64,
                   margin_m: float) -> tuple[list[tuple[str, ...]] | None, float]:
    """First order of moves (together, left first, right first) whose joint paths keep ``margin_m``."""
    def path_min(a: dict[str, F64], b: dict[str, F64]) -> float:
        return min(geo.distance(a["left"] + _min_jerk(s) * (b["left"] - a["left"]),
                                a["right"] + _min_jerk(s) * (b["right"] - a["right"]))
                   for s in np.linspace(0.0, 1.0, 11))

    end = {"left": ql, "right": qr}
    mid_l = {"left": ql, "right": q_cur["right"]}
    mid_r = {"left": q_cur["left"], "right": qr}
    options: list[tuple[list[tuple[str, ...]], list[tuple[dict[str, F64], dict[str, F64]]]]] = [
               ([("left", "right")], [(q_cur, end)]),
               ([("left",), ("right",)], [(q_cur, mid_l), (mid_l, end)]),
               ([("right",), ("left",)], [(q_cur, mid_r), (mid_r, end)])]
    best = 0.0
    for sched, legs in options:
        d = min(path_min(a, b) for a, b in legs)
        best = max(best, d)
        if d >= margin_m:
            return sched, d
    return None, best


def _gripper_down() -> F64:
    """Gripper z axis pointing down, fingers across (the orientation constraint of §IV-B)."""
    return np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def run_trial(seed: int, cfg: TrialConfig, estimator_forest: Any, hand_weights: F64 | None,
              hand_means: F64 | None) -> TrialResult:
    """Run one trial; the result's metrics hold what the bench aggregates.

    Args:
        seed: trial seed (start posture, friction, camera noise).
        cfg: trial parameters.
        estimator_forest: trained body-part forest.
        hand_weights, hand_means: right-hand movement model (robot frame) from the user's profile.
    """
    from dressbot.sim.render import configure_gl

    configure_gl()  # MUJOCO_GL must be chosen before mujoco is first imported (control.ik imports it)
    from dressbot.control.ik import IKConfig
    from dressbot.sim import CameraSpec, SceneBuilder
    from dressbot.sim.scenario import BAXTER_HEAD_TOPVIEW

    rng = np.random.default_rng(np.random.SeedSequence([seed, 31]))
    body = topview_user(cfg.body_size, cfg.right_limitation)
    q_user = relaxed_pose(body, rng, cfg.start_jitter_deg)
    mu = float(rng.uniform(*cfg.friction_range))
    jp = JacketParams(**{**{k: getattr(cfg.jacket, k) for k in cfg.jacket.__dataclass_fields__ if k != "tube"},
                         "friction_coefficient": mu})
    cam = TopViewCameraConfig()
    T_rc = cam.T_robot_camera()
    events: list[tuple[float, str, str]] = []
    metrics: dict[str, Any] = {"mode": cfg.mode, "right_limitation": cfg.right_limitation, "mu": mu}

    b = SceneBuilder(timestep_s=0.002).add_robot("baxter", pos=(0.0, 0.0, BASE_HEIGHT_M))
    b.add_body_xml(user_mjcf(body))
    # the preset's mount and intrinsics with this system's pitch (TopViewCameraConfig)
    b.add_camera(CameraSpec(name=BAXTER_HEAD_TOPVIEW.name, pos=(0.0, 0.0, 0.0),
                            R_parent_optical=tuple((float(r[0]), float(r[1]), float(r[2])) for r in T_rc[:3, :3]),
                            fovy_deg=cam.fovy_deg, width=cam.width, height=cam.height,
                            site=BAXTER_HEAD_TOPVIEW.site))
    world = b.build(seed=seed)
    try:
        for name, q in START_Q.items():
            world.arm(name).set_q(q)
        world.set_joint_positions(body.qpos_dict(q_user))
        # 1. the one pose estimate, from the MuJoCo head-camera depth frame
        from dressbot.tasks.jacket.table2 import calibrate_head

        sim_cam = world.camera(BAXTER_HEAD_TOPVIEW.name)
        T_base = np.eye(4)
        T_base[2, 3] = -BASE_HEIGHT_M
        T_rc_sim = T_base @ sim_cam.T_world_camera
        if not np.allclose(T_rc_sim, T_rc, atol=1e-3) or not np.allclose(sim_cam.K, cam.K(), atol=1e-3):
            log.warning("the scene's head camera differs from the training camera; using the scene's")
        depth = sim_cam.depth()
        est = UpperBodyPoseEstimator(estimator_forest, sim_cam.K, T_rc_sim, calibrate_head(cam, cfg.body_size))
        if cfg.oracle_labels:
            from dressbot.perception.body_parts import extract_foreground, extract_joints

            truth_frame = TopViewRenderer(cam).render(body_geometry(body, q_user[None]), noise=False)
            dep, fg = extract_foreground(depth, sim_cam.K, T_rc_sim, est.head)
            joints = extract_joints(np.where(fg, truth_frame.label, -1), dep, sim_cam.K, T_rc_sim).p_robot_m
        else:
            joints = est.estimate(depth).p_robot_m
        truth = body.part_centres(q_user[None])[0]
        metrics["pose_error_m"] = {"r_hand": float(np.linalg.norm(joints[7] - truth[7])),
                                   "r_forearm": float(np.linalg.norm(joints[5] - truth[5]))}
        # 2. Table I
        mode = cfg.mode
        if mode != "naive" and (hand_weights is None or hand_means is None):
            # no movement model in the profile (the hand was seen too rarely): place at the hand
            events.append((0.0, "no_user_model", "naive placement instead"))
            metrics["fallback_naive"] = True
            mode = "naive"
        plan: JacketPlan = plan_table1(joints, hand_weights, hand_means, mode, cfg.plan)
        metrics["offset_m"] = float(np.linalg.norm(plan.armhole_target - plan.p_hand))
        metrics["target_to_true_hand_m"] = float(np.linalg.norm(plan.armhole_target - truth[7]))
        if plan.choice is not None:
            metrics["region"] = plan.choice.region.value
            metrics["region_fallback"] = plan.choice.fallback
        geo = _ArmGeometry(world)
        ik_cfg = IKConfig()
        R_down = _gripper_down()
        q_cur = {n: world.arm(n).q() for n in ("left", "right")}
        right_state = ArmholeState()
        t = 0.0
        min_dist = math.inf
        peak = {"left": 0.0, "right": 0.0}
        left_ok = False
        for step in plan.steps:
            goals: dict[str, F64] = {}
            for name, p in (("left", step.left), ("right", step.right)):
                if p is None:
                    continue
                ik = _ik(name, p, R_down, q_cur, ik_cfg)
                if not ik.converged:
                    ik = _ik(name, p, None, q_cur, ik_cfg)
                    events.append((t, "ik_position_only", f"step {step.step} {name}"))
                if not ik.converged:
                    raise DressbotError(f"step {step.step}: {name} gripper cannot reach "
                                        f"{np.round(p, 3).tolist()} (error {ik.position_error_m * 1000:.0f} mm)")
                goals[name] = np.asarray(ik.q_rad, dtype=float)
                log.debug("step %d %s IK err %.3f m, max |dq| %.2f rad", step.step, name, ik.position_error_m,
                          float(np.max(np.abs(goals[name] - q_cur[name]))))
            # minimum distance between the arms along the planned joint path: move both arms together,
            # or one after the other; if no order keeps the margin, move the left goal away (+y)
            ql_goal = goals.get("left", q_cur["left"])
            qr_goal = goals.get("right", q_cur["right"])
            schedule = None
            for attempt in range(4):
                schedule, d_path = _safe_schedule(geo, q_cur, ql_goal, qr_goal, cfg.plan.min_arm_distance_m)
                if schedule is not None or step.left is None:
                    break
                # further "towards the left shoulder" (and 3 cm higher) each try
                l_area = np.asarray(plan.steps[0].left, dtype=float)
                frac = min(1.0, 0.3 * (attempt + 1))
                new_left = step.left + frac * (l_area - step.left) + [0.0, 0.0, 0.03 * (attempt + 1)]
                ql_goal = np.asarray(_ik("left", new_left, None, q_cur, ik_cfg).q_rad, dtype=float)
                events.append((t, "min_distance_adjust", f"step {step.step}: {d_path:.3f} m"))
            if schedule is None:
                raise SafetyStop(f"step {step.step}: no arm motion keeps {cfg.plan.min_arm_distance_m} m "
                                 "between the arms", reason="min_arm_distance")
            metrics.setdefault("planned_min_arm_distance_m", math.inf)
            metrics["planned_min_arm_distance_m"] = min(metrics["planned_min_arm_distance_m"], d_path)
            for movers in schedule:
                q0 = dict(q_cur)
                goal = {"left": ql_goal if "left" in movers else q0["left"],
                        "right": qr_goal if "right" in movers else q0["right"]}
                n_ticks = int(round(cfg.plan.move_time_s / cfg.control_period_s))
                n_settle = int(round(cfg.settle_time_s / cfg.control_period_s))
                n_sub = max(1, int(round(cfg.control_period_s / world.timestep_s)))
                T_move = cfg.plan.move_time_s
                for k in range(1, n_ticks + n_settle + 1):
                    s_now = min(1.0, k / n_ticks)
                    s = _min_jerk(s_now)
                    # min-jerk velocity feed-forward plus a proportional correction (gain in 1/s)
                    sd = (30 * s_now**2 - 60 * s_now**3 + 30 * s_now**4) / T_move if k <= n_ticks else 0.0
                    for name in ("left", "right"):
                        arm = world.arm(name)
                        dq = goal[name] - q0[name]
                        q_des = q0[name] + s * dq
                        arm.command_joint_velocities(sd * dq + cfg.tracking_gain_per_s * (q_des - arm.q()))
                    world.step(n_sub)
                    t += cfg.control_period_s
                    if k % 5 == 0:
                        min_dist = min(min_dist, geo.distance(world.arm("left").q(), world.arm("right").q()))
                    if step.step in (3, 4, 5) and right_state.segment >= 0:
                        p_tip = world.arm("right").tip_pose().p - [0, 0, BASE_HEIGHT_M]
                        res = advance_armhole(right_state, arm_chain(body, q_user), armhole_centre(p_tip, jp), jp)
                        if res is not None:
                            world.arm("right").set_external_force(res.force_on_gripper_n)
                            peak["right"] = max(peak["right"], float(np.linalg.norm(res.force_on_gripper_n)))
                        if right_state.caught:
                            world.arm("right").set_external_force(np.zeros(3))
                            raise SafetyStop(f"step {step.step}: armhole caught "
                                             f"({right_state.peak_force_n:.1f} N)", reason="force_limit")
                    if k >= n_ticks and all(float(np.max(np.abs(goal[n] - world.arm(n).q()))) < 0.01
                                            for n in ("left", "right")):
                        break
                q_cur = {n: world.arm(n).q() for n in ("left", "right")}
            for name, p in (("left", step.left), ("right", step.right)):
                if p is not None:
                    err = float(np.linalg.norm(world.arm(name).tip_pose().p - [0, 0, BASE_HEIGHT_M] - p))
                    log.debug("step %d %s gripper error %.3f m", step.step, name, err)
                    metrics["max_gripper_goal_error_m"] = max(metrics.get("max_gripper_goal_error_m", 0.0), err)
            if step.step == 2:
                # the user reaches into the right armhole within the real joint ranges
                ring = armhole_centre(world.arm("right").tip_pose().p - [0, 0, BASE_HEIGHT_M], jp)
                metrics["ring_placement_error_m"] = float(np.linalg.norm(ring - plan.armhole_target))
                reach = user_reach(body, q_user, ring, "right")
                metrics["reach_residual_m"] = reach["residual_m"]
                metrics["reach_joint_travel_rad"] = reach["joint_travel_rad"]
                metrics["reach_range_used"] = reach["range_used"]
                clearance = jp.armhole_radius_m - hand_radius_m(body.size)
                if reach["residual_m"] <= clearance:
                    q_user = reach["q"]
                    right_state.segment, right_state.depth_m = 0, 0.5 * arm_chain(body, q_user)[0].length_m
                    events.append((t, "hand_in_armhole", f"{reach['residual_m'] * 1000:.0f} mm"))
                else:
                    events.append((t, "armhole_out_of_reach", f"{reach['residual_m'] * 1000:.0f} mm"))
                    break
            if step.step == 6:
                ring_l = armhole_centre(world.arm("left").tip_pose().p - [0, 0, BASE_HEIGHT_M], jp)
                reach_l = user_reach(body, q_user, ring_l, "left", with_part="upper_arm")
                metrics["left_reach_residual_m"] = reach_l["residual_m"]
                metrics["left_ring_from_shoulder_m"] = (
                    ring_l - body.joint_positions(q_user)["left_shoulder"]).round(3).tolist()
                left_ok = reach_l["residual_m"] <= jp.armhole_radius_m
                events.append((t, "left_arm_in" if left_ok else "left_arm_missed",
                               f"{reach_l['residual_m'] * 1000:.0f} mm"))
        world.arm("right").set_external_force(np.zeros(3))
        success = bool(right_state.done and left_ok)
        metrics.update(min_arm_distance_m=min_dist, right_done=right_state.done, left_done=left_ok,
                       right_segment=right_state.segment, slid_off=right_state.slid_off)
        return TrialResult(success, t, peak, events, metrics)
    except SafetyStop as exc:
        metrics.update(failure=exc.reason)
        return TrialResult(False, 0.0, {}, [*events, (0.0, "safety_stop", str(exc))], metrics)
    except DressbotError as exc:
        metrics.update(failure=type(exc).__name__)
        return TrialResult(False, 0.0, {}, [*events, (0.0, "error", str(exc))], metrics)
    finally:
        world.close()

"""Execution of a seed 001 trial in the shared MuJoCo world (``dressbot.sim``), instead of the kinematic robot.

The world holds the Baxter (base 0.93 m above the floor), the :class:`dressbot.humans.Mannequin` and a
Kinect v2-like depth camera (512 x 424, ~60 deg vertical field of view) at the pose of
:class:`~dressbot.tasks.tshirt.kinect.KinectParams`. The wrist and shoulder are clicked in the camera's
*rendered* depth image; both arms are driven by the resolved-rate controller (seed 000 eq. (1)) along
the reach + DMP plan; the garment force of each armhole (from the gripper's *actual* pose) is applied as
the external force at the gripper tip, and the failure detector reads the robot's own endpoint-force
estimate (joint-torque noise, seed 001's median filter) — ``SimArm.estimated_wrench()``.

Slower than the kinematic robot (~10x); used by ``dressbot tshirt run --robot sim`` and a slow test.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.core.rng import substream
from dressbot.core.transforms import make_transform
from dressbot.garments.tshirt import ArmholeModel, sample_tshirt_params
from dressbot.tasks.tshirt.kinect import calibrate, pick_landmark
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.system import (
    LearnedSkill,
    TrialOutcome,
    TShirtScenario,
    _failure_onset,
    plan_arm,
    skill_for,
)
from dressbot.tasks.tshirt.teach import gripper_rotation

F64 = NDArray[np.float64]

CAMERA = "kinect2"
#: weight of the orientation rows in the resolved-rate least squares: position is tracked first, the
#: taught orientation as far as Baxter's workspace allows (it is out of reach near the fingertips)
ORIENTATION_WEIGHT = 0.3
#: cap on the commanded angular velocity [rad/s]: a large orientation error would otherwise saturate the
#: joint-velocity limits and the (uniformly scaled) command would stop tracking the position too
MAX_ROTATION_RAD_S = 0.3


def build_world(scenario: TShirtScenario, inclination_deg: float, seed: int) -> Any:
    """The MuJoCo world of one trial: Baxter + mannequin + Kinect v2-like camera."""
    from dressbot.control.wrench import WrenchEstimatorConfig
    from dressbot.humans import Mannequin as HumansMannequin
    from dressbot.humans import MannequinParams as HumansParams
    from dressbot.sim import CameraSpec, SceneBuilder
    from dressbot.sim.world import rotation_tuple

    base_z = scenario.mannequin.robot_base_z_m
    mq = HumansMannequin(HumansParams(inclination_deg=inclination_deg))
    b = SceneBuilder(timestep_s=0.002)
    b.add_robot("baxter", pos=(0.0, 0.0, base_z))
    b.add_body_xml(mq.mjcf())
    kin = scenario.kinect
    T = kin.T_robot_camera()
    fovy = math.degrees(2.0 * math.atan(0.5 * kin.height / kin.fy_px))
    pos = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3] + base_z))
    b.add_camera(CameraSpec(CAMERA, pos, rotation_tuple(T[:3, :3]), fovy, kin.width, kin.height))
    b.wrench = WrenchEstimatorConfig(median_window=scenario.sensor.median_window)
    return b.build(seed=seed)


def run_trial_sim(scenario: TShirtScenario, seed: int, skill: LearnedSkill | None = None) -> TrialOutcome:
    """One testing-phase trial in the MuJoCo world (deterministic by ``seed``)."""
    from dressbot.control import ResolvedRateController
    from dressbot.control.ik import solve_ik_for_arm
    from dressbot.control.resolved_rate import damped_pinv

    scenario.validate()
    sk = skill if skill is not None else skill_for(scenario)
    jitter = float(substream(seed, "posture").normal(0.0, scenario.inclination_jitter_deg))
    inclination = scenario.inclination_deg + jitter
    m = Mannequin(inclination, scenario.mannequin)  # the same geometry, robot frame, for the mechanics
    world = build_world(scenario, inclination, seed)
    base = np.array([0.0, 0.0, scenario.mannequin.robot_base_z_m])
    try:
        cam = world.camera(CAMERA)
        T_robot_cam = make_transform(cam.T_world_camera[:3, :3], cam.T_world_camera[:3, 3] - base)
        rng_cam = substream(seed, "perception")
        cal = calibrate(scenario.kinect, rng_cam, K=cam.K, T_robot_camera=T_robot_cam)
        depth = cam.depth()
        points = {a: {k: pick_landmark(depth, cam.K, T_robot_cam, getattr(m.arms[a], k), cal, scenario.kinect,
                                       rng_cam) for k in ("wrist", "shoulder")} for a in ARMS}
        true = {a: {k: getattr(m.arms[a], k).copy() for k in ("wrist", "shoulder")} for a in ARMS}
        lm_err = max(float(np.linalg.norm(points[a][k] - true[a][k])) for a in ARMS for k in points[a])
        garment = sample_tshirt_params(scenario.garment, substream(seed, "garment"))
        plans = {}
        models = {}
        for arm in ARMS:
            home = np.array(scenario.teacher.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])
            plans[arm] = plan_arm(sk, arm, points, scenario, home)
            models[arm] = ArmholeModel(garment, m.arms[arm].segments)
            sim_arm = world.arm(arm)
            R0 = gripper_rotation(plans[arm].approach[0])
            ik = solve_ik_for_arm(sim_arm, plans[arm].p[0] + base, R0)
            if not ik.converged:  # the taught orientation is out of reach here: position first
                ik = solve_ik_for_arm(sim_arm, plans[arm].p[0] + base, None)
            sim_arm.set_q(ik.q_rad)
        ctl = ResolvedRateController(gain_per_s=(4.0, 4.0, 4.0, 2.0, 2.0, 2.0),
                                     max_angular_speed_rad_s=MAX_ROTATION_RAD_S)
        w_rot = ORIENTATION_WEIGHT
        dt = 1.0 / scenario.rate_hz
        n_sub = max(1, int(round(dt / world.timestep_s)))
        n = min(len(plans[a].t_s) for a in ARMS)
        filt: dict[str, list[float]] = {a: [] for a in ARMS}
        true_f: dict[str, list[float]] = {a: [] for a in ARMS}
        tips: dict[str, list[F64]] = {a: [] for a in ARMS}
        track_err = 0.0
        events: list[tuple[float, str, str]] = []
        detected_at = None
        c0 = plans[ARMS[0]].clothing_start_s
        for i in range(n):
            t = float(plans[ARMS[0]].t_s[i])
            for arm in ARMS:
                pl = plans[arm]
                j = min(i + 1, n - 1)
                v_ff = np.concatenate([(pl.p[j] - pl.p[i]) / dt, np.zeros(3)])
                sa = world.arm(arm)
                p_now, R_now = sa.tip_pose()
                v = ctl.twist(pl.p[j] + base, gripper_rotation(pl.approach[j]), p_now, R_now) + v_ff
                W = np.r_[1.0, 1.0, 1.0, w_rot, w_rot, w_rot]
                qd = damped_pinv(W[:, None] * sa.jacobian(), ctl.damping) @ (W * v)
                sa.command_joint_velocities(qd)
            world.step(n_sub)
            for arm in ARMS:
                sa = world.arm(arm)
                pose = sa.tip_pose()
                p_tip = pose.p - base
                track_err = max(track_err, float(np.linalg.norm(p_tip - plans[arm].p[min(i + 1, n - 1)])))
                upd = models[arm].update(t, p_tip, pose.R[:, 2])
                sa.set_external_force(upd.force_on_gripper_n)
                filt[arm].append(float(np.linalg.norm(sa.estimated_wrench()[:3])))
                true_f[arm].append(float(np.linalg.norm(upd.force_on_gripper_n)))
                if t >= c0:
                    tips[arm].append(p_tip)
            if (scenario.detector_threshold_n is not None and t >= c0
                    and any(filt[a][-1] > scenario.detector_threshold_n for a in ARMS)):
                detected_at = t
                events.append((t, "failure_detected", "force threshold exceeded: stop"))
                break
    finally:  # also on a safety stop, an unreachable pose or a perception failure (DressbotError)
        world.close()
    events.append((0.0, "max_tracking_error_m", f"{track_err:.4f}"))
    outcome: dict[str, str] = {}
    depth_m: dict[str, float] = {}
    ok_all = detected_at is None
    for arm in ARMS:
        st = models[arm].state
        segs = m.arms[arm].segments
        need = segs[0].length_m + segs[1].length_m + scenario.success_fraction * segs[2].length_m
        depth_m[arm] = st.depth_m
        events += [(te, f"{arm}_{what}", "") for te, what in st.events]
        ok = st.state == "on_arm" and st.depth_m >= need
        outcome[arm] = "success" if ok else (
            ("stuck_on_arm" if st.depth_m > segs[0].length_m else "stuck_on_hand") if st.state == "on_arm"
            else st.state)
        ok_all &= ok
    events.sort(key=lambda e: e[0])
    onset = _failure_onset(models, outcome) if not ok_all else None
    t_rec = np.asarray(np.arange(len(filt[ARMS[0]])) * dt - c0, dtype=np.float64)
    keep = t_rec >= -1e-9
    return TrialOutcome(
        success=bool(ok_all), outcome=outcome, depth_m=depth_m, t_s=t_rec[keep],
        force_norm_n={a: np.asarray(filt[a])[keep] for a in ARMS},
        force_true_n={a: np.asarray(true_f[a])[keep] for a in ARMS},
        failure_onset_s=None if onset is None else onset - c0,
        detected_s=None if detected_at is None else detected_at - c0,
        events=events, landmark_error_m=lm_err, calibration_rms_m=cal.rms_m,
        p_tip={a: np.asarray(tips[a]) for a in ARMS},
    )

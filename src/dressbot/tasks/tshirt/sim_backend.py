"""Seed 001 in the shared MuJoCo world (``dressbot.sim``): teaching, perception, execution, detection.

The world holds the Baxter (base 0.93 m above the floor), the :class:`dressbot.humans.Mannequin` at the
scenario's placement (a 5th-percentile female "soft mannequin" placed inside Baxter's dexterous
workspace, see :class:`~dressbot.tasks.tshirt.mannequin.MannequinParams`) and a Kinect v2-like depth
camera (512 x 424, ~60 deg vertical field of view) at the pose of
:class:`~dressbot.tasks.tshirt.kinect.KinectParams`.

* **Teaching** (:func:`teach_sim`): the arms are gravity-compensated position servos; the scripted
  teacher's hands are stood in for by the resolved-rate controller (seed 000 eq. (1)) pulling each gripper
  along the human-like path of :func:`~dressbot.tasks.tshirt.teach.teacher_path`, while the grippers hold
  the T-shirt (the armhole mechanics run and push back through ``set_external_force``). The demonstration
  is what the arm's own ``tip_pose()`` reports, plus the recording noise of Fig. 5.
* **Perception**: the wrist and shoulder are clicked in the camera's *rendered* depth image (rendered
  once per trial), the camera is calibrated to the robot by Horn's method.
* **Execution** (:func:`run_trial_sim`): both arms follow the reach + generalised DMP plan with the
  resolved-rate controller; the garment force of each armhole (from the gripper's *actual* pose) is
  applied at the gripper tip, and the failure detector reads the robot's own endpoint-force estimate
  (joint-torque noise, damped pseudo-inverse, seed 001's median filter): ``SimArm.estimated_wrench()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dressbot.control.trajectory import minimum_jerk
from dressbot.core.rng import substream
from dressbot.core.transforms import make_transform, matrix_from_quat, quat_from_matrix
from dressbot.core.transforms import unit_quat_product as _quat_mul_batch
from dressbot.garments.tshirt import ArmholeModel, sample_tshirt_params
from dressbot.perception.calibration import Calibration
from dressbot.tasks.tshirt.kinect import calibrate, pick_landmark
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.system import (
    LearnedSkill,
    Plan,
    TrialOutcome,
    TShirtScenario,
    _failure_onset,
    learn,
    plan_arm,
)
from dressbot.tasks.tshirt.teach import (
    REACH_FIRST_FRACTION,
    gripper_rotation,
    teacher_path,
)
from dressbot.tasks.tshirt.trajectory import Demonstration

F64 = NDArray[np.float64]

CAMERA = "kinect2"
#: weight of the orientation rows in the resolved-rate least squares (position is tracked first)
ORIENTATION_WEIGHT = 0.5
#: cap on the commanded angular velocity [rad/s]
MAX_ROTATION_RAD_S = 0.5
#: resolved-rate gains [1/s] (linear x3, angular x3)
GAINS_PER_S = (5.0, 5.0, 5.0, 3.0, 3.0, 3.0)
#: physics time step [s]; the control rate (``TShirtScenario.rate_hz``) sets the sub-steps per command
TIMESTEP_S = 0.002


def build_world(scenario: TShirtScenario, inclination_deg: float, seed: int) -> Any:
    """The MuJoCo world of one trial: Baxter + mannequin (scenario placement) + Kinect v2-like camera."""
    from dressbot.control.wrench import WrenchEstimatorConfig
    from dressbot.humans import Mannequin as HumansMannequin
    from dressbot.sim import CameraSpec, SceneBuilder
    from dressbot.sim.world import rotation_tuple

    base_z = scenario.mannequin.robot_base_z_m
    mq = HumansMannequin(scenario.mannequin.humans_params(inclination_deg))
    b = SceneBuilder(timestep_s=TIMESTEP_S)
    b.add_robot("baxter", pos=(0.0, 0.0, base_z))
    b.add_body_xml(mq.mjcf())
    kin = scenario.kinect
    T = kin.T_robot_camera()
    fovy = math.degrees(2.0 * math.atan(0.5 * kin.height / kin.fy_px))
    pos = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3] + base_z))
    b.add_camera(CameraSpec(CAMERA, pos, rotation_tuple(T[:3, :3]), fovy, kin.width, kin.height))
    b.wrench = WrenchEstimatorConfig(median_window=scenario.sensor.median_window)
    return b.build(seed=seed)


def _perceive(world: Any, scenario: TShirtScenario, m: Mannequin, rng: np.random.Generator
              ) -> tuple[dict[str, dict[str, F64]], float, Calibration]:
    """Calibrate the camera and click both arms' wrist and shoulder in one rendered depth image."""
    base = np.array([0.0, 0.0, scenario.mannequin.robot_base_z_m])
    cam = world.camera(CAMERA)
    T_robot_cam = make_transform(cam.T_world_camera[:3, :3], cam.T_world_camera[:3, 3] - base)
    cal = calibrate(scenario.kinect, rng, K=cam.K, T_robot_camera=T_robot_cam)
    depth = cam.depth()  # the only render of the trial
    points = {a: {k: pick_landmark(depth, cam.K, T_robot_cam, getattr(m.arms[a], k), cal, scenario.kinect, rng)
                  for k in ("wrist", "shoulder")} for a in ARMS}
    err = max(float(np.linalg.norm(points[a][k] - getattr(m.arms[a], k))) for a in ARMS for k in points[a])
    return points, err, cal


@dataclass
class _Reach:
    """Reference of the reaching part: joint-space segment, then the planned Cartesian approach line."""

    q_ref: F64  # (n_joint + 1, 7) [rad]
    p_plan: F64  # (n_steps + 1, 3) planned reach + the clothing start, base frame [m]
    R: F64  # (3, 3) gripper orientation of the approach
    n_joint: int
    ik_error_m: float


@dataclass
class _Driver:
    """Resolved-rate tracking of both grippers at the control rate (base-frame targets)."""

    world: Any
    base: F64
    dt_s: float

    def __post_init__(self) -> None:
        from dressbot.control import ResolvedRateController

        self.ctl = ResolvedRateController(gain_per_s=GAINS_PER_S, max_angular_speed_rad_s=MAX_ROTATION_RAD_S)
        self.n_sub = max(1, int(round(self.dt_s / self.world.timestep_s)))
        self.W = np.r_[1.0, 1.0, 1.0, ORIENTATION_WEIGHT, ORIENTATION_WEIGHT, ORIENTATION_WEIGHT]

    def place(self, arm: str, p: F64, R: F64) -> float:
        """Set the arm's joints by IK at a base-frame pose; returns the IK position error [m]."""
        from dressbot.control.ik import solve_ik_for_arm

        sa = self.world.arm(arm)
        ik = solve_ik_for_arm(sa, p + self.base, R)
        if not ik.converged:
            ik = solve_ik_for_arm(sa, p + self.base, None)
        sa.set_q(ik.q_rad)
        return float(ik.position_error_m)

    def plan_reach(self, arm: str, p_plan: F64, R_start: F64, n_steps: int) -> _Reach:
        """The reaching part of a plan (seed 001: "a plain position controller") on Baxter.

        ``p_plan`` (>= n_steps + 1, 3): the planned reach (:func:`~dressbot.tasks.tshirt.teach.reach_path`)
        followed by the clothing start at index ``n_steps``. The part up to the pre-reach point (the first
        ``REACH_FIRST_FRACTION`` of the steps) is a joint-space minimum-jerk move from the arm's home joints
        to the IK solution there (a Cartesian line from home with the forward-pointing gripper runs
        Baxter's e0 joint into its limit); the final straight approach to the clothing start is tracked
        in Cartesian space with the resolved-rate controller.
        """
        sa = self.world.arm(arm)
        q_home = sa.q().copy()
        n_j = max(1, int(round(REACH_FIRST_FRACTION * n_steps)))
        self.place(arm, p_plan[n_steps], R_start)  # IK branch of the clothing start, then the pre-reach
        err = self.place(arm, p_plan[n_j], R_start)
        q_pre = sa.q().copy()
        sa.set_q(q_home)
        q_ref = q_home + minimum_jerk(np.arange(n_j + 1) / n_j)[:, None] * (q_pre - q_home)
        return _Reach(q_ref, p_plan[: n_steps + 1].copy(), R_start, n_j, err)

    def command_reach(self, arm: str, reach: _Reach, i: int) -> None:
        """The reach command at control step ``i`` (0 <= i < n_steps)."""
        if i < reach.n_joint:
            sa = self.world.arm(arm)
            q_ref, q_next = reach.q_ref[i], reach.q_ref[i + 1]
            sa.command_joint_velocities((q_next - q_ref) / self.dt_s + GAINS_PER_S[0] * (q_next - sa.q()))
            return
        self.command(arm, reach.p_plan[i + 1], reach.R, (reach.p_plan[i + 1] - reach.p_plan[i]) / self.dt_s)

    def command(self, arm: str, p_des: F64, R_des: F64, v_ff: F64) -> None:
        """One joint-velocity command towards ``(p_des, R_des)`` with the path velocity ``v_ff`` [m/s]."""
        from dressbot.control.resolved_rate import damped_pinv

        sa = self.world.arm(arm)
        p_now, R_now = sa.tip_pose()
        v = self.ctl.twist(p_des + self.base, R_des, p_now, R_now)
        v[:3] += v_ff
        qd = damped_pinv(self.W[:, None] * sa.jacobian(), self.ctl.damping) @ (self.W * v)
        sa.command_joint_velocities(qd)

    def step(self) -> None:
        self.world.step(self.n_sub)

    def tip(self, arm: str) -> tuple[F64, F64]:
        """Actual gripper-tip pose in the robot base frame (p (3,) [m], R (3, 3))."""
        pose = self.world.arm(arm).tip_pose()
        return pose.p - self.base, pose.R


@dataclass
class SimTeaching:
    """A world-recorded demonstration and what the taught motion did to the garment.

    Attributes:
        demo: the recorded demonstration (arm tip poses + recording noise).
        outcome: arm -> final armhole state of the teaching run ("on_arm", "caught_fingers", ...).
        depth_m: arm -> armhole depth along the arm at the end [m].
        tracking_error_m: largest distance of the arm's tip from the teacher's path [m].
    """

    demo: Demonstration
    outcome: dict[str, str]
    depth_m: dict[str, float]
    tracking_error_m: float


def teach_sim(scenario: TShirtScenario | None = None, seed: int = 0) -> Demonstration:
    """Kinesthetic demonstration recorded from the simulated Baxter (see :func:`teach_sim_run`)."""
    return teach_sim_run(scenario, seed).demo


def teach_sim_run(scenario: TShirtScenario | None = None, seed: int = 0) -> SimTeaching:
    """Kinesthetic demonstration recorded from the simulated Baxter (deterministic by ``seed``).

    The teacher guides each back-drivable gripper (holding its armhole) along the human-like taught path
    at ``scenario.demo_inclination_deg``; the file is the arm's ``tip_pose()`` at the teacher's rate plus
    the recording noise of ``scenario.teacher``. Landmarks are perceived in the rendered depth image.
    """
    sc = scenario if scenario is not None else TShirtScenario()
    p = sc.teacher
    m = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    world = build_world(sc, sc.demo_inclination_deg, seed)
    base = np.array([0.0, 0.0, sc.mannequin.robot_base_z_m])
    rng_path = substream(seed, "teacher_path")
    rng_rec = substream(seed, "record_noise")
    try:
        points, _, _ = _perceive(world, sc, m, substream(seed, "teach_perception"))
        drv = _Driver(world, base, 1.0 / p.rate_hz)
        garment = sample_tshirt_params(sc.garment, substream(seed, "teach_garment"))
        paths: dict[str, F64] = {}
        rots: dict[str, F64] = {}
        t = np.zeros(0)
        models = {}
        q_reach: dict[str, _Reach] = {}
        n_r = int(round(p.reach_s * p.rate_hz))
        for arm in ARMS:
            home = np.array(p.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])
            t, paths[arm], a = teacher_path(m.arms[arm], p, home, rng_path)
            rots[arm] = gripper_rotation(a)
            q_reach[arm] = drv.plan_reach(arm, paths[arm], rots[arm], n_r)
            models[arm] = ArmholeModel(garment, m.arms[arm].segments)
        n = len(t)
        P = {a: np.zeros((n, 3)) for a in ARMS}
        Q = {a: np.zeros((n, 4)) for a in ARMS}
        track = 0.0
        for i in range(n):
            for arm in ARMS:
                pt, Rt = drv.tip(arm)
                P[arm][i], Q[arm][i] = pt, quat_from_matrix(Rt)
                upd = models[arm].update(float(t[i]), pt, Rt[:, 2])
                world.arm(arm).set_external_force(upd.force_on_gripper_n)
                if i < n_r:  # the teacher brings the gripper to the fingers
                    drv.command_reach(arm, q_reach[arm], i)
                    continue
                track = max(track, float(np.linalg.norm(pt - paths[arm][i])))
                j = min(i + 1, n - 1)
                drv.command(arm, paths[arm][j], rots[arm], (paths[arm][j] - paths[arm][i]) * p.rate_hz)
            drv.step()
    finally:
        world.close()
    for arm in ARMS:
        P[arm] = P[arm] + rng_rec.normal(0.0, p.record_noise_m, size=P[arm].shape)
        rv = rng_rec.normal(0.0, p.record_noise_rad, size=(n, 3))
        ang = np.linalg.norm(rv, axis=1)
        axis = rv / np.maximum(ang, 1e-12)[:, None]
        dq = np.c_[np.cos(ang / 2), axis * np.sin(ang / 2)[:, None]]
        Q[arm] = np.stack([_quat_mul_batch(dq[k:k + 1], Q[arm][k])[0] for k in range(n)])
    demo = Demonstration(t, P, Q, clothing_start_s=p.reach_s, inclination_deg=sc.demo_inclination_deg,
                         landmarks=points)
    return SimTeaching(demo, {a: models[a].state.state for a in ARMS},
                       {a: float(models[a].state.depth_m) for a in ARMS}, track)


_TEACHINGS: dict[Any, SimTeaching] = {}
_SKILLS: dict[Any, LearnedSkill] = {}


def _key(scenario: TShirtScenario) -> tuple[Any, ...]:
    return (scenario.demo_seed, scenario.demo_inclination_deg, scenario.teacher, scenario.mannequin,
            scenario.kinect, scenario.garment, scenario.sensor, scenario.rate_hz)


def sim_teaching(scenario: TShirtScenario) -> SimTeaching:
    """The scenario's world-recorded teaching run (seed ``scenario.demo_seed``; cached per process)."""
    k = _key(scenario)
    if k not in _TEACHINGS:
        _TEACHINGS[k] = teach_sim_run(scenario, scenario.demo_seed)
    return _TEACHINGS[k]


def sim_skill_for(scenario: TShirtScenario) -> LearnedSkill:
    """The skill learned from the world-recorded demonstration of the scenario (cached per process)."""
    k = (*_key(scenario), scenario.dmp)
    if k not in _SKILLS:
        _SKILLS[k] = learn(sim_teaching(scenario).demo, scenario.dmp)
    return _SKILLS[k]


def run_trial_sim(scenario: TShirtScenario, seed: int, skill: LearnedSkill | None = None) -> TrialOutcome:
    """One testing-phase trial in the MuJoCo world (deterministic by ``seed``).

    ``skill`` defaults to the one learned from the world-recorded demonstration (:func:`sim_skill_for`).
    """
    scenario.validate()
    sk = skill if skill is not None else sim_skill_for(scenario)
    jitter = float(substream(seed, "posture").normal(0.0, scenario.inclination_jitter_deg))
    inclination = scenario.inclination_deg + jitter
    m = Mannequin(inclination, scenario.mannequin)  # the same geometry, robot frame, for the mechanics
    world = build_world(scenario, inclination, seed)
    base = np.array([0.0, 0.0, scenario.mannequin.robot_base_z_m])
    dt = 1.0 / scenario.rate_hz
    try:
        points, lm_err, cal = _perceive(world, scenario, m, substream(seed, "perception"))
        garment = sample_tshirt_params(scenario.garment, substream(seed, "garment"))
        drv = _Driver(world, base, dt)
        plans: dict[str, Plan] = {}
        R_plan: dict[str, F64] = {}
        models = {}
        q_reach: dict[str, _Reach] = {}
        n_r = int(round(scenario.reach_s * scenario.rate_hz))
        for arm in ARMS:
            home = np.array(scenario.teacher.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])
            plans[arm] = pl = plan_arm(sk, arm, points, scenario, home)
            q = pl.q if pl.q is not None else np.stack([quat_from_matrix(gripper_rotation(a)) for a in pl.approach])
            R_plan[arm] = np.stack([matrix_from_quat(qi) for qi in q])
            models[arm] = ArmholeModel(garment, m.arms[arm].segments)
            q_reach[arm] = drv.plan_reach(arm, pl.p, R_plan[arm][n_r], n_r)
        n = min(len(plans[a].t_s) for a in ARMS)
        c0 = plans[ARMS[0]].clothing_start_s
        thr = scenario.detector_threshold_n
        n_back = int(round(scenario.back_off_s * scenario.rate_hz))
        filt: dict[str, list[float]] = {a: [] for a in ARMS}
        true_f: dict[str, list[float]] = {a: [] for a in ARMS}
        tips: dict[str, list[F64]] = {a: [] for a in ARMS}
        track_err = 0.0
        events: list[tuple[float, str, str]] = []
        detected_at: float | None = None
        back: dict[str, tuple[F64, F64]] = {}
        i = k_back = 0
        while (detected_at is None and i < n) or (detected_at is not None and k_back < n_back):
            t = float(plans[ARMS[0]].t_s[i]) if detected_at is None else detected_at + k_back * dt
            for arm in ARMS:
                pl = plans[arm]
                p_tip, R_tip = drv.tip(arm)
                if detected_at is None and i >= n_r:
                    track_err = max(track_err, float(np.linalg.norm(p_tip - pl.p[i])))
                upd = models[arm].update(t, p_tip, R_tip[:, 2])
                sa = world.arm(arm)
                sa.set_external_force(upd.force_on_gripper_n)
                filt[arm].append(float(np.linalg.norm(sa.estimated_wrench()[:3])))
                true_f[arm].append(float(np.linalg.norm(upd.force_on_gripper_n)))
                if t >= c0:
                    tips[arm].append(p_tip)
                if detected_at is None and i < n_r:
                    drv.command_reach(arm, q_reach[arm], i)
                elif detected_at is None:
                    j = min(i + 1, n - 1)
                    drv.command(arm, pl.p[j], R_plan[arm][j], (pl.p[j] - pl.p[i]) / dt)
                else:  # seed 001: stop and back off along the recent motion
                    p_stop, d = back[arm]
                    s0 = float(minimum_jerk(np.array([k_back / n_back]))[0])
                    s1 = float(minimum_jerk(np.array([(k_back + 1) / n_back]))[0])
                    drv.command(arm, p_stop - scenario.back_off_m * s1 * d, R_plan[arm][min(i, n - 1)],
                                -scenario.back_off_m * (s1 - s0) / dt * d)
            if (detected_at is None and thr is not None and t >= c0
                    and any(filt[a][-1] > thr for a in ARMS)):
                detected_at = t
                events.append((t, "failure_detected", "force threshold exceeded: stop and back off"))
                for arm in ARMS:
                    pl = plans[arm]
                    v = pl.p[i] - pl.p[max(0, i - 10)]
                    nv = float(np.linalg.norm(v))
                    back[arm] = (pl.p[i].copy(), v / nv if nv > 1e-9 else -pl.approach[i])
            drv.step()
            if detected_at is None:
                i += 1
            else:
                k_back += 1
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
        tracking_error_m=track_err,
    )


def measure_workspace(scenario: TShirtScenario | None = None, inclinations_deg: tuple[float, ...] = (0.0,),
                      n_points: int = 8, track: bool = True) -> list[dict[str, Any]]:
    """How well the simulated Baxter reaches the taught clothing path at each inclination.

    For each inclination (absolute, [deg]) and arm: point-wise IK (``solve_ik_for_arm``) at ``n_points``
    poses from the clothing start (2 cm before the fingertips) to the goal (before the shoulder), grasp
    point above the limb axis, gripper orientation as taught at ``scenario.demo_inclination_deg``; and,
    if ``track``, the largest tip distance [m] / approach-axis deviation [deg] while the resolved-rate
    controller follows the whole clothing path from the IK solution at its start.

    Returns rows ``{"inclination_deg", "arm", "ik_max_error_m", "ik_converged_fraction",
    "track_max_error_m", "track_max_tilt_deg"}``.
    """
    from dressbot.control.ik import solve_ik_for_arm

    sc = scenario if scenario is not None else TShirtScenario()
    p = sc.teacher
    taught = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    base = np.array([0.0, 0.0, sc.mannequin.robot_base_z_m])
    n_r = int(round(p.reach_s * p.rate_hz))
    rows: list[dict[str, Any]] = []
    for inc in inclinations_deg:
        m = Mannequin(inc, sc.mannequin)
        world = build_world(sc, inc, 0)
        try:
            drv = _Driver(world, base, 1.0 / p.rate_hz)
            paths: dict[str, F64] = {}
            rots: dict[str, F64] = {}
            for arm in ARMS:
                home = np.array(p.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])
                _, paths[arm], _ = teacher_path(m.arms[arm], p, home, substream(0, "teacher_path"))
                rots[arm] = gripper_rotation(taught.arms[arm].segments[0].axis)
                errs, conv = [], 0
                sa = world.arm(arm)
                q0 = sa.q().copy()
                for k in np.linspace(n_r, len(paths[arm]) - 1, n_points).round().astype(int):
                    ik = solve_ik_for_arm(sa, paths[arm][k] + base, rots[arm])
                    errs.append(float(ik.position_error_m))
                    conv += int(ik.converged)
                sa.set_q(q0)
                rows.append({"inclination_deg": float(inc), "arm": arm, "ik_max_error_m": max(errs),
                             "ik_converged_fraction": conv / n_points})
            if track:
                for arm in ARMS:
                    drv.place(arm, paths[arm][n_r], rots[arm])
                worst = {a: [0.0, 0.0] for a in ARMS}
                n = len(paths[ARMS[0]])
                for i in range(n_r, n):
                    j = min(i + 1, n - 1)
                    for arm in ARMS:
                        drv.command(arm, paths[arm][j], rots[arm], (paths[arm][j] - paths[arm][i]) * p.rate_hz)
                    drv.step()
                    for arm in ARMS:
                        pt, R = drv.tip(arm)
                        tilt = math.degrees(math.acos(float(np.clip(R[:, 2] @ rots[arm][:, 2], -1.0, 1.0))))
                        worst[arm][0] = max(worst[arm][0], float(np.linalg.norm(pt - paths[arm][j])))
                        worst[arm][1] = max(worst[arm][1], tilt)
                for row in rows[-2:]:
                    row["track_max_error_m"], row["track_max_tilt_deg"] = worst[row["arm"]]
        finally:
            world.close()
    return rows

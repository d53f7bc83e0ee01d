"""Seed 001 on a robot: the teaching run, the testing-phase trial and failure detection, on any backend.

One loop for every backend (:func:`~dressbot.tasks.tshirt.scene.open_setup`: the MuJoCo Baxter, or the
kinematic ablation), written against the robot protocol only: each control period it reads the grippers'
``tip_pose()`` / ``jacobian()`` / ``estimated_wrench()``, sends ``command_joint_velocities`` to both arms and
calls ``robot.step()``. The simulator is used for scene set-up (teleporting an arm for the workspace check)
and to register the T-shirt (:class:`~dressbot.garments.tshirt.TShirtGarment`, stepped by the world from the
grippers' poses, its forces acting on the grippers). Truth is read in two named places, for evaluation only:
the garment's final state (the trial's outcome, the failure onset) and the true garment force
(:func:`oracle_garment_force`, recorded beside the estimate).

* **Teaching** (:func:`teach_run`): the arms hold the T-shirt (grippers closed on the armholes); the scripted
  teacher's hands are stood in for by the controllers pulling each gripper along the human-like path of
  :func:`~dressbot.tasks.tshirt.teach.teacher_path`. The demonstration is what the arm's own ``tip_pose()``
  reports, plus the recording noise of Fig. 5.
* **Perception**: the wrist and shoulder are clicked in the camera's depth image (rendered once per run),
  the camera is calibrated to the robot by Horn's method (:func:`~dressbot.tasks.tshirt.kinect.perceive_landmarks`).
* **Testing** (:func:`run_trial`): both arms follow the reach + generalised DMP plan; the failure detector
  reads the robot's endpoint-force estimate (``Arm.estimated_wrench()``, seed 001's median filter) and, above
  its threshold, stops and backs off.

Control: the reach's first part is a joint-space minimum-jerk move (velocity feed-forward plus a joint
position correction); the rest is the weighted resolved-rate controller of
:class:`~dressbot.control.weighted_resolved_rate.WeightedResolvedRate` (``TShirtScenario.tracking``) with the
path velocity as feed-forward.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.control.ik import IKResult, solve_ik
from dressbot.control.trajectory import minimum_jerk
from dressbot.control.weighted_resolved_rate import PoseTarget, TipState, WeightedResolvedRate
from dressbot.core.errors import InputError, SafetyStop, SimulationDiverged
from dressbot.core.geometry import vector_norm
from dressbot.core.rng import substream
from dressbot.core.transforms import make_transform, matrices_from_quats, quat_from_matrix
from dressbot.garments.tshirt import ArmholeModel, TShirtGarment, TShirtParams, sample_tshirt_params
from dressbot.tasks.remote import ROS
from dressbot.tasks.tshirt.kinect import Landmarks, perceive_landmarks
from dressbot.tasks.tshirt.mannequin import ARMS, Mannequin
from dressbot.tasks.tshirt.scene import Setup, open_setup
from dressbot.tasks.tshirt.system import (
    GarmentModel,
    LearnedSkill,
    Plan,
    TrialOutcome,
    TShirtScenario,
    learn,
    plan_arm,
)
from dressbot.tasks.tshirt.teach import (
    REACH_FIRST_FRACTION,
    add_recording_noise,
    gripper_rotation,
    taught_approach,
    teacher_path,
)
from dressbot.tasks.tshirt.trajectory import Demonstration

if TYPE_CHECKING:
    from dressbot.sim.interfaces import Robot

F64 = NDArray[np.float64]

#: gain of the joint-position correction during the joint-space part of the reach [1/s]
REACH_JOINT_GAIN_PER_S = 5.0


def home_position(scenario: TShirtScenario, arm: str) -> F64:
    """The teacher's gripper home of ``arm`` (left as given, right mirrored in y), base frame [m]."""
    return np.array(scenario.teacher.home_m) * np.array([1.0, 1.0 if arm == "left" else -1.0, 1.0])


@dataclass
class Reach:
    """Reference of the reaching part: joint-space segment, then the planned Cartesian approach line."""

    q_ref: F64  # (n_joint + 1, 7) [rad]
    p_plan: F64  # (n_steps + 1, 3) planned reach + the clothing start, base frame [m]
    R: F64  # (3, 3) gripper orientation of the approach, base frame
    n_joint: int
    ik_error_m: float


class Tracker:
    """Both grippers of a robot tracking targets given in the robot's base frame, through the protocol.

    Args:
        robot: any robot-protocol implementation.
        controller: the task-space controller.
    """

    def __init__(self, robot: Robot, controller: WeightedResolvedRate) -> None:
        self.robot = robot
        self.controller = controller
        base = robot.base_pose()
        self._p_base = np.asarray(base.p, dtype=float)
        self._R_base = np.asarray(base.R, dtype=float)
        self.dt_s = float(robot.control_period_s)

    def tip(self, arm: str) -> tuple[F64, F64]:
        """Actual gripper-tip pose in the robot base frame (p (3,) [m], R (3, 3))."""
        pose = self.robot.arm(arm).tip_pose()
        return self._R_base.T @ (pose.p - self._p_base), self._R_base.T @ pose.R

    def command(self, arm: str, p_des: F64, R_des: F64, v_ff: F64) -> None:
        """One joint-velocity command towards ``(p_des, R_des)`` (base frame) with the path velocity ``v_ff``
        (3,) [m/s]."""
        a = self.robot.arm(arm)
        Rb = self._R_base
        target = PoseTarget(self._p_base + Rb @ p_des, Rb @ R_des, Rb @ v_ff)
        a.command_joint_velocities(self.controller.command(TipState.from_arm(a), target))

    def ik(self, arm: str, p: F64, R: F64 | None, q_seed: F64 | None = None) -> IKResult:
        """IK of ``arm`` at a base-frame pose (position only if the pose does not converge), seeded at
        ``q_seed`` (default: the arm's joints now); the robot does not move."""
        q_init = {n: a.q() for n, a in self.robot.arms.items()}
        if q_seed is not None:
            q_init[arm] = q_seed
        ik = solve_ik(self.robot.name, arm, p, R, q_init=q_init)
        if not ik.converged and R is not None:
            ik = solve_ik(self.robot.name, arm, p, None, q_init=q_init)
        return ik

    def place(self, arm: str, p: F64, R: F64) -> float:
        """Scene set-up (simulator only): teleport the arm to the IK solution of a base-frame pose; returns
        the IK position error [m]."""
        ik = self.ik(arm, p, R)
        self.robot.sim.teleport(arm, ik.q_rad)
        return float(ik.position_error_m)

    def plan_reach(self, arm: str, p_plan: F64, R_start: F64, n_steps: int) -> Reach:
        """The reaching part of a plan (seed 001: "a plain position controller") on Baxter.

        ``p_plan`` (>= n_steps + 1, 3): the planned reach (:func:`~dressbot.tasks.tshirt.teach.reach_path`)
        followed by the clothing start at index ``n_steps``. The part up to the pre-reach point (the first
        ``REACH_FIRST_FRACTION`` of the steps) is a joint-space minimum-jerk move from the arm's current joints
        to the IK solution there, in the IK branch of the clothing start (a Cartesian line from home with the
        forward-pointing gripper runs Baxter's e0 joint into its limit); the final straight approach to the
        clothing start is tracked in Cartesian space.
        """
        q_home = self.robot.arm(arm).q()
        n_j = max(1, int(round(REACH_FIRST_FRACTION * n_steps)))
        start = self.ik(arm, p_plan[n_steps], R_start)
        pre = self.ik(arm, p_plan[n_j], R_start, q_seed=start.q_rad)
        q_ref = q_home + minimum_jerk(np.arange(n_j + 1) / n_j)[:, None] * (pre.q_rad - q_home)
        return Reach(q_ref, p_plan[: n_steps + 1].copy(), R_start, n_j, float(pre.position_error_m))

    def command_reach(self, arm: str, reach: Reach, i: int) -> None:
        """The reach command at control step ``i`` (0 <= i < n_steps)."""
        if i < reach.n_joint:
            a = self.robot.arm(arm)
            q_ref, q_next = reach.q_ref[i], reach.q_ref[i + 1]
            a.command_joint_velocities((q_next - q_ref) / self.dt_s + REACH_JOINT_GAIN_PER_S * (q_next - a.q()))
            return
        self.command(arm, reach.p_plan[i + 1], reach.R, (reach.p_plan[i + 1] - reach.p_plan[i]) / self.dt_s)


def hand_over_tshirt(robot: Robot, params: TShirtParams, mannequin: Mannequin,
                     model: GarmentModel = "reduced") -> TShirtGarment:
    """Scene set-up: put the T-shirt's armholes between the fingers, close both grippers on them and register
    the garment with the world (``robot.sim.add_garment``). Each robot arm dresses the mannequin arm in
    front of it (``mannequin.arms[arm]``, robot base frame). ``model``: the reduced-order shirt or the
    flex sleeves (:class:`~dressbot.garments.flex.shirt.FlexTShirtCoupling`, read the same way: its
    ``armholes[arm].state``)."""
    if robot.sim is None:
        raise InputError("robot: the T-shirt model needs a simulator (robot.sim is None on a real robot)")
    base = robot.base_pose()
    chains = {a: mannequin.arms[a].segments for a in ARMS}
    garment: Any
    if model == "flex":
        from dressbot.garments.flex.shirt import FlexTShirtCoupling

        garment = FlexTShirtCoupling(params, chains, base.p, base.R)
    else:
        garment = TShirtGarment(params, chains, base.p, base.R)
    for a in ARMS:
        robot.arm(a).close_gripper()
    robot.sim.add_garment(garment)
    return garment


def oracle_garment_force(robot: Robot, arm: str) -> float:
    """Oracle read (simulator only, evaluation): the norm of the true garment force on ``arm``'s gripper [N]."""
    return vector_norm(robot.sim.true_external_force(arm))


def perceive(setup: Setup, scenario: TShirtScenario, mannequin: Mannequin, rng: np.random.Generator) -> Landmarks:
    """Calibrate the Kinect to the robot and click both arms' wrist and shoulder in one depth image."""
    base = setup.robot.base_pose()
    if setup.marker is None:
        raise InputError("setup: the T-shirt scene has no calibration marker (build it with scene.open_setup)")
    return perceive_landmarks(setup.camera, make_transform(base.R, base.p), mannequin, scenario.kinect, rng,
                              setup.marker)


@dataclass
class Teaching:
    """A demonstration recorded from a robot's arms and what the taught motion did to the garment.

    Attributes:
        demo: the recorded demonstration (arm tip poses + recording noise).
        outcome: arm -> final armhole state of the teaching run ("on_arm", "caught_fingers", ...).
        depth_m: arm -> armhole depth along the arm at the end [m].
        tracking_error_m: largest distance of the arm's tip from the teacher's path [m].
        robot: the backend it was recorded on.
    """

    demo: Demonstration
    outcome: dict[str, str]
    depth_m: dict[str, float]
    tracking_error_m: float
    robot: str = "sim"


class Teacher:
    """Seed 001's teacher guiding both back-drivable arms (each gripper holding its armhole) along the
    human-like taught path of :func:`~dressbot.tasks.tshirt.teach.teacher_path` at the mannequin's posture.

    The teacher's hands are stood in for by the grippers' controllers pulling each arm along that path
    (:meth:`guide`, once per control period): the reach (the teacher brings the gripper to the fingers),
    then the clothing part. ``tracking_error_m`` is the largest distance of a tip from the path during the
    clothing part.
    """

    def __init__(self, robot: Robot, scenario: TShirtScenario, mannequin: Mannequin, rng: np.random.Generator) -> None:
        p = scenario.teacher
        self.trk = Tracker(robot, scenario.tracking)
        self.rate_hz = p.rate_hz
        self.n_reach = int(round(p.reach_s * p.rate_hz))
        self.paths: dict[str, F64] = {}
        self.rots: dict[str, F64] = {}
        self.reach: dict[str, Reach] = {}
        self.t_s = np.zeros(0)
        for arm in ARMS:
            self.t_s, self.paths[arm], a = teacher_path(mannequin.arms[arm], p, home_position(scenario, arm), rng)
            self.rots[arm] = gripper_rotation(a)
            self.reach[arm] = self.trk.plan_reach(arm, self.paths[arm], self.rots[arm], self.n_reach)
        self.n = len(self.t_s)
        self.tracking_error_m = 0.0

    def guide(self, i: int) -> None:
        """Both arms' commands at sample ``i`` (0 <= i < n) of the taught path."""
        n, trk = self.n, self.trk
        for arm in ARMS:
            if i < self.n_reach:  # the teacher brings the gripper to the fingers
                trk.command_reach(arm, self.reach[arm], i)
                continue
            path = self.paths[arm]
            pt, _ = trk.tip(arm)
            self.tracking_error_m = max(self.tracking_error_m, vector_norm(pt - path[i]))
            j = min(i + 1, n - 1)
            trk.command(arm, path[j], self.rots[arm], (path[j] - path[i]) * self.rate_hz)


def teach_run(scenario: TShirtScenario | None = None, seed: int = 0, backend: str = "sim") -> Teaching:
    """Kinesthetic demonstration recorded from the robot's arms (deterministic by ``seed``).

    The teacher (:class:`Teacher`) guides each back-drivable gripper (holding its armhole) along the
    human-like taught path at ``scenario.demo_inclination_deg``; the file is the arm's ``tip_pose()`` (base
    frame) at the teacher's rate plus the recording noise of ``scenario.teacher``. Landmarks are clicked in
    the depth image. ``--robot ros``: the served simulator's teacher guides the arms while this process
    only records (:func:`~dressbot.tasks.tshirt.remote.record_teaching`).
    """
    sc = scenario if scenario is not None else TShirtScenario()
    p = sc.teacher
    if abs(p.rate_hz - sc.rate_hz) > 1e-9:
        raise InputError(f"teacher.rate_hz ({p.rate_hz}) must equal rate_hz ({sc.rate_hz}): the teacher records "
                         "once per control period")
    m = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    if backend == ROS:
        from dressbot.tasks.tshirt.remote import TEACH, connect_tshirt, record_teaching

        rig, setup, _ = connect_tshirt(sc, seed, TEACH)
        robot = setup.robot
        close = rig.close
    else:
        setup = open_setup(backend, sc, sc.demo_inclination_deg, seed)
        robot = setup.robot
        close = robot.close
    rng_rec = substream(seed, "record_noise")
    try:
        lm = perceive(setup, sc, m, substream(seed, "teach_perception"))
        if backend == ROS:
            taught = record_teaching(rig, Tracker(robot, sc.tracking), sc)
        else:
            garment = hand_over_tshirt(robot, sample_tshirt_params(sc.garment, substream(seed, "teach_garment")), m)
            teacher = Teacher(robot, sc, m, substream(seed, "teacher_path"))
            P = {a: np.zeros((teacher.n, 3)) for a in ARMS}
            Q = {a: np.zeros((teacher.n, 4)) for a in ARMS}
            for i in range(teacher.n):
                for arm in ARMS:
                    pt, Rt = teacher.trk.tip(arm)
                    P[arm][i], Q[arm][i] = pt, quat_from_matrix(Rt)
                teacher.guide(i)
                robot.step()
            arms = garment.armholes
            taught = Taught(teacher.t_s, P, Q, {a: arms[a].state.state for a in ARMS},
                            {a: float(arms[a].state.depth_m) for a in ARMS}, teacher.tracking_error_m)
    finally:
        close()
    P, Q = {}, {}
    for arm in ARMS:
        P[arm], Q[arm] = add_recording_noise(taught.p_m[arm], taught.q_wxyz[arm], p, rng_rec)
    demo = Demonstration(taught.t_s, P, Q, clothing_start_s=p.reach_s, inclination_deg=sc.demo_inclination_deg,
                         landmarks=lm.points)
    return Teaching(demo, taught.outcome, taught.depth_m, taught.tracking_error_m, backend)


class Taught(NamedTuple):
    """What a teaching run recorded before the recording noise: times (n,) [s], per arm tip positions
    (n, 3) [m] and orientations (n, 4) (w, x, y, z) in the base frame, the armholes' final state and depth
    [m], the teacher's largest tracking error [m]."""

    t_s: F64
    p_m: dict[str, F64]
    q_wxyz: dict[str, F64]
    outcome: dict[str, str]
    depth_m: dict[str, float]
    tracking_error_m: float


_TEACHINGS: dict[Any, Teaching] = {}
_SKILLS: dict[Any, LearnedSkill] = {}


def _key(scenario: TShirtScenario, backend: str) -> tuple[Any, ...]:
    return (backend, scenario.demo_seed, scenario.demo_inclination_deg, scenario.teacher, scenario.mannequin,
            scenario.kinect, scenario.garment, scenario.sensor, scenario.rate_hz, scenario.tracking)


def teaching_for(scenario: TShirtScenario, backend: str = "sim") -> Teaching:
    """The scenario's teaching run on ``backend`` (``"sim"``, ``"kinematic"`` or ``"ros"``: taught over ROS
    against the served simulator; seed ``scenario.demo_seed``; cached per process)."""
    k = _key(scenario, backend)
    if k not in _TEACHINGS:
        _TEACHINGS[k] = teach_run(scenario, scenario.demo_seed, backend)
    return _TEACHINGS[k]


def skill_for(scenario: TShirtScenario, backend: str = "sim") -> LearnedSkill:
    """The skill learned from the scenario's demonstration recorded on ``backend`` (cached per process)."""
    k = (*_key(scenario, backend), scenario.dmp)
    if k not in _SKILLS:
        _SKILLS[k] = learn(teaching_for(scenario, backend).demo, scenario.dmp)
    return _SKILLS[k]


@dataclass
class TrialSetup:
    """The scene of one testing-phase trial (:func:`set_up_trial`): the robot holds the T-shirt by both
    armholes in front of the mannequin at the trial's inclination.

    Attributes:
        scenario: the trial's scenario.
        seed: the trial seed.
        skill: the learned skill the controller generalises.
        backend: ``"sim"`` or ``"kinematic"``.
        mannequin: the mannequin's geometry (robot base frame) at the trial's inclination.
        setup: the robot, the Kinect and the calibration marker.
        garment: the T-shirt registered with the world (read for evaluation only); ``--robot ros``: the
            served one (:class:`~dressbot.tasks.tshirt.remote.ServedTShirt`).
        rig: ``--robot ros``: the remote robot (:class:`~dressbot.tasks.remote.RemoteRig`), else None.
    """

    scenario: TShirtScenario
    seed: int
    skill: LearnedSkill
    backend: str
    mannequin: Mannequin
    setup: Setup
    garment: TShirtGarment
    rig: Any = None

    def true_force_n(self, robot: Robot, arm: str) -> float:
        """Oracle (for the record, never the controller's input): |true external force| on ``arm`` [N]."""
        if self.rig is not None:
            return float(self.garment.force_n(robot, arm))  # type: ignore[attr-defined]
        return oracle_garment_force(robot, arm)

    def close(self) -> None:
        """Close the robot (``--robot ros``: keep the served T-shirt's final state, then disconnect)."""
        if self.rig is not None:
            self.garment.freeze()  # type: ignore[attr-defined]
            self.rig.close()
        else:
            self.setup.robot.close()


@dataclass
class ControllerRun:
    """What seed 001's controller did in one trial (:func:`run_controller`): its perception, its records and
    how it ended."""

    landmarks: Landmarks | None = None
    clothing_start_s: float = 0.0
    force_norm_n: dict[str, list[float]] = field(default_factory=lambda: {a: [] for a in ARMS})
    force_true_n: dict[str, list[float]] = field(default_factory=lambda: {a: [] for a in ARMS})
    p_tip: dict[str, list[F64]] = field(default_factory=lambda: {a: [] for a in ARMS})
    tracking_error_m: float = 0.0
    detected_at_s: float | None = None
    stopped: str | None = None
    #: a flex garment's divergence (the trial's ``diverged`` ending), else None
    diverged: str | None = None
    events: list[tuple[float, str, str]] = field(default_factory=list)


def set_up_trial(scenario: TShirtScenario, seed: int, skill: LearnedSkill | None = None,
                 backend: str = "sim") -> TrialSetup:
    """The scene of one testing-phase trial (deterministic by ``seed``): the mannequin's posture, the robot
    and camera, the T-shirt handed over. ``skill`` defaults to :func:`skill_for` on ``backend``. Close with
    ``trial.setup.robot.close()``."""
    scenario.validate()
    sk = skill if skill is not None else skill_for(scenario, backend)
    if backend == ROS:  # the served simulator builds the scene with set_up_scene
        from dressbot.tasks.tshirt.remote import connect_tshirt

        rig, setup, served = connect_tshirt(scenario, seed)
        return TrialSetup(scenario, seed, sk, backend, trial_mannequin(scenario, seed), setup,
                          served, rig)  # type: ignore[arg-type]
    m, setup, garment = set_up_scene(scenario, seed, backend)
    return TrialSetup(scenario, seed, sk, backend, m, setup, garment)


def trial_mannequin(scenario: TShirtScenario, seed: int) -> Mannequin:
    """The mannequin's geometry (robot frame) at the seed's jittered inclination."""
    jitter = float(substream(seed, "posture").normal(0.0, scenario.inclination_jitter_deg))
    return Mannequin(scenario.inclination_deg + jitter, scenario.mannequin)


def set_up_scene(scenario: TShirtScenario, seed: int, backend: str) -> tuple[Mannequin, Setup, TShirtGarment]:
    """The scene part of :func:`set_up_trial`: the mannequin, the robot and camera, the T-shirt handed over."""
    m = trial_mannequin(scenario, seed)  # the same geometry, robot frame, for the mechanics
    setup = open_setup(backend, scenario, m.inclination_deg, seed)
    try:
        garment = hand_over_tshirt(setup.robot, sample_tshirt_params(scenario.garment, substream(seed, "garment")), m,
                                   scenario.garment_model)
    except BaseException:
        setup.robot.close()
        raise
    return m, setup, garment


def run_controller(trial: TrialSetup, robot: Robot) -> ControllerRun:
    """Seed 001's testing phase on ``robot`` (the trial's robot, or a proxy of it): perceive the landmarks,
    generalise the skill to them, follow the plan with both arms and, when the failure detector's filtered
    force passes its threshold, stop and back off. A safety stop ends the run (``run.stopped``)."""
    scenario, sk, m, setup, seed = trial.scenario, trial.skill, trial.mannequin, trial.setup, trial.seed
    dt = float(robot.control_period_s)
    run = ControllerRun()
    filt, true_f, tips, events = run.force_norm_n, run.force_true_n, run.p_tip, run.events
    t = 0.0
    try:
        run.landmarks = lm = perceive(setup, scenario, m, substream(seed, "perception"))
        trk = Tracker(robot, scenario.tracking)
        plans: dict[str, Plan] = {}
        R_plan: dict[str, F64] = {}
        reach: dict[str, Reach] = {}
        n_r = int(round(scenario.reach_s * scenario.rate_hz))
        for arm in ARMS:
            plans[arm] = pl = plan_arm(sk, arm, lm.points, scenario, home_position(scenario, arm))
            q = pl.q if pl.q is not None else np.stack([quat_from_matrix(gripper_rotation(a)) for a in pl.approach])
            R_plan[arm] = matrices_from_quats(q)
            reach[arm] = trk.plan_reach(arm, pl.p, R_plan[arm][n_r], n_r)
        n = min(len(plans[a].t_s) for a in ARMS)
        run.clothing_start_s = c0 = plans[ARMS[0]].clothing_start_s
        thr = scenario.detector_threshold_n
        n_back = int(round(scenario.back_off_s * scenario.rate_hz))
        detected_at: float | None = None
        back: dict[str, tuple[F64, F64]] = {}
        i = k_back = 0
        while (detected_at is None and i < n) or (detected_at is not None and k_back < n_back):
            t = float(plans[ARMS[0]].t_s[i]) if detected_at is None else detected_at + k_back * dt
            # every arm's readings of this period come before any command: a safety stop raised by one
            # arm's command keeps the period's readings (the force that tripped the monitor among them)
            for arm in ARMS:
                p_tip, _ = trk.tip(arm)
                if detected_at is None and i >= n_r:
                    run.tracking_error_m = max(run.tracking_error_m, vector_norm(p_tip - plans[arm].p[i]))
                filt[arm].append(vector_norm(robot.arm(arm).estimated_wrench()[:3]))
                true_f[arm].append(trial.true_force_n(robot, arm))
                if t >= c0:
                    tips[arm].append(p_tip)
            for arm in ARMS:
                pl = plans[arm]
                if detected_at is None and i < n_r:
                    trk.command_reach(arm, reach[arm], i)
                elif detected_at is None:
                    j = min(i + 1, n - 1)
                    trk.command(arm, pl.p[j], R_plan[arm][j], (pl.p[j] - pl.p[i]) / dt)
                else:  # seed 001: stop and back off along the recent motion
                    p_stop, d = back[arm]
                    s0 = minimum_jerk(k_back / n_back)
                    s1 = minimum_jerk((k_back + 1) / n_back)
                    trk.command(arm, p_stop - scenario.back_off_m * s1 * d, R_plan[arm][min(i, n - 1)],
                                -scenario.back_off_m * (s1 - s0) / dt * d)
            if (detected_at is None and thr is not None and t >= c0
                    and any(filt[a][-1] > thr for a in ARMS)):
                run.detected_at_s = detected_at = t
                events.append((t, "failure_detected", "force threshold exceeded: stop and back off"))
                for arm in ARMS:
                    pl = plans[arm]
                    v = pl.p[i] - pl.p[max(0, i - 10)]
                    nv = vector_norm(v)
                    back[arm] = (pl.p[i].copy(), v / nv if nv > 1e-9 else -pl.approach[i])
            robot.step()
            if detected_at is None:
                i += 1
            else:
                k_back += 1
    except SafetyStop as exc:  # the robot's one safety monitor stopped the arms: the trial ends, a failure
        run.stopped = str(exc)
        events.append((t, "safety_stop", run.stopped))
    except SimulationDiverged as exc:  # a flex T-shirt blew up (docs/cloth.md, "Stability"): not scored
        run.stopped = run.diverged = str(exc)
        events.append((t, "diverged", run.diverged))
    return run


def required_depth_m(trial: TrialSetup, arm: str) -> float:
    """The armhole depth along ``arm`` from the fingertips that counts as dressed [m]: hand, forearm and
    ``scenario.success_fraction`` of the upper arm."""
    segs = trial.mannequin.arms[arm].segments
    return float(segs[0].length_m + segs[1].length_m + trial.scenario.success_fraction * segs[2].length_m)


def armhole_outcomes(trial: TrialSetup) -> tuple[dict[str, str], dict[str, float]]:
    """Seed 001's success criterion per arm, by the garment's state now (evaluation): ``"success"`` when
    the armhole is on the arm at least ``scenario.success_fraction`` of the way up the upper arm, else the
    failure (``stuck_on_hand`` / ``stuck_on_arm`` / the armhole's state); and the depths [m]."""
    outcome: dict[str, str] = {}
    depth_m: dict[str, float] = {}
    for arm in ARMS:
        st = trial.garment.armholes[arm].state
        segs = trial.mannequin.arms[arm].segments
        depth_m[arm] = st.depth_m
        ok = st.state == "on_arm" and st.depth_m >= required_depth_m(trial, arm)
        outcome[arm] = "success" if ok else (
            ("stuck_on_arm" if st.depth_m > segs[0].length_m else "stuck_on_hand") if st.state == "on_arm"
            else st.state)
    return outcome, depth_m


def evaluate_trial(trial: TrialSetup, run: ControllerRun) -> TrialOutcome:
    """The trial's outcome: a success when both arms meet the criterion (:func:`armhole_outcomes`) and the
    controller neither detected a failure nor was stopped; with the records of the run."""
    outcome, depth_m = armhole_outcomes(trial)
    if run.diverged is not None:
        outcome = dict.fromkeys(outcome, "diverged")
    ok_all = run.detected_at_s is None and run.stopped is None and all(o == "success" for o in outcome.values())
    events = list(run.events)
    for arm in ARMS:
        events += [(te, f"{arm}_{what}", "") for te, what in trial.garment.armholes[arm].state.events]
    events.sort(key=lambda e: e[0])
    onset = failure_onset(trial.garment.armholes, outcome) if not ok_all else None
    filt, true_f = run.force_norm_n, run.force_true_n  # complete periods (run_controller samples both arms first)
    n_rec = min(min(len(filt[a]), len(true_f[a])) for a in ARMS)
    c0 = run.clothing_start_s
    t_rec = np.asarray(np.arange(n_rec) * trial.setup.robot.control_period_s - c0, dtype=np.float64)
    keep = t_rec >= -1e-9
    lm = run.landmarks
    if lm is None:
        raise InputError("run: the controller ended before perceiving the landmarks")
    return TrialOutcome(
        success=bool(ok_all), outcome=outcome, depth_m=depth_m, t_s=t_rec[keep],
        force_norm_n={a: np.asarray(filt[a][:n_rec])[keep] for a in ARMS},
        force_true_n={a: np.asarray(true_f[a][:n_rec])[keep] for a in ARMS},
        failure_onset_s=None if onset is None else onset - c0,
        detected_s=None if run.detected_at_s is None else run.detected_at_s - c0,
        events=events, landmark_error_m=lm.error_m(), calibration_rms_m=lm.calibration.rms_m,
        p_tip={a: np.asarray(run.p_tip[a]) for a in ARMS},
        tracking_error_m=run.tracking_error_m, robot=trial.backend, flex=_flex_record(trial.garment),
    )


def _flex_record(garment: Any) -> dict[str, Any]:
    """A flex T-shirt's vertex count, cloth stepping speed and divergence; {} for the reduced-order one."""
    from dressbot.garments.flex.shirt import FlexTShirtCoupling

    if not isinstance(garment, FlexTShirtCoupling):
        return {}
    return {"vertices": garment.n_vertices, "cloth_real_time_factor": round(garment.real_time_factor, 3),
            "diverged": garment.diverged}


def run_trial(scenario: TShirtScenario, seed: int, skill: LearnedSkill | None = None,
              backend: str = "sim") -> TrialOutcome:
    """One testing-phase trial on ``backend`` (``"sim"`` or ``"kinematic"``; deterministic by ``seed``):
    :func:`set_up_trial`, :func:`run_controller`, :func:`evaluate_trial`.

    ``skill`` defaults to the one learned from the demonstration recorded on the same backend
    (:func:`skill_for`).
    """
    trial = set_up_trial(scenario, seed, skill, backend)
    try:  # also on an unreachable pose or a perception failure (DressbotError)
        run = run_controller(trial, trial.setup.robot)
    finally:
        trial.close()
    return evaluate_trial(trial, run)


def failure_onset(armholes: Mapping[str, ArmholeModel], outcome: Mapping[str, str]) -> float | None:
    """Earliest mechanical onset among the failed arms: catch/miss/drop event or start of the final sticking."""
    times = []
    for arm, mod in armholes.items():
        if outcome[arm] == "success":
            continue
        st = mod.state
        if st.state in ("caught_fingers", "missed", "dropped"):
            first_bad = next((te for te, what in st.events
                              if what in ("caught_on_fingers", "missed_arm", "garment_slipped_from_gripper")), None)
            if first_bad is not None:
                times.append(first_bad)
        elif st.stuck_since_s is not None:
            times.append(st.stuck_since_s)
    return min(times) if times else None


def measure_workspace(scenario: TShirtScenario | None = None, inclinations_deg: tuple[float, ...] = (0.0,),
                      n_points: int = 8, track: bool = True, backend: str = "sim") -> list[dict[str, Any]]:
    """How well the robot reaches the taught clothing path at each inclination.

    For each inclination (absolute, [deg]) and arm: point-wise IK at ``n_points`` poses from the clothing
    start (2 cm before the fingertips) to the goal (before the shoulder), grasp point above the limb axis,
    gripper orientation as taught at ``scenario.demo_inclination_deg``; and, if ``track``, the largest tip
    distance [m] / approach-axis deviation [deg] while the tracking controller follows the whole clothing
    path from the IK solution at its start (placed there by a simulator teleport).

    Returns rows ``{"inclination_deg", "arm", "ik_max_error_m", "ik_converged_fraction",
    "track_max_error_m", "track_max_tilt_deg", "safety_stop", "tracked_fraction"}``: a safety stop (the
    arms meeting the mannequin) ends the tracking, named in ``safety_stop`` ("" if none), with the part
    of the path tracked until then.
    """
    sc = scenario if scenario is not None else TShirtScenario()
    p = sc.teacher
    taught = Mannequin(sc.demo_inclination_deg, sc.mannequin)
    n_r = int(round(p.reach_s * p.rate_hz))
    rows: list[dict[str, Any]] = []
    for inc in inclinations_deg:
        m = Mannequin(inc, sc.mannequin)
        setup = open_setup(backend, sc, inc, 0)
        robot = setup.robot
        try:
            trk = Tracker(robot, sc.tracking)
            paths: dict[str, F64] = {}
            rots: dict[str, F64] = {}
            for arm in ARMS:
                _, paths[arm], _ = teacher_path(m.arms[arm], p, home_position(sc, arm), substream(0, "teacher_path"))
                rots[arm] = gripper_rotation(taught_approach(taught.arms[arm].segments[0].axis, p.approach_pitch_deg))
                errs, conv = [], 0
                q_init = {n: a.q() for n, a in robot.arms.items()}
                for k in np.linspace(n_r, len(paths[arm]) - 1, n_points).round().astype(int):
                    ik = solve_ik(robot.name, arm, paths[arm][k], rots[arm], q_init=q_init)
                    errs.append(float(ik.position_error_m))
                    conv += int(ik.converged)
                rows.append({"inclination_deg": float(inc), "arm": arm, "ik_max_error_m": max(errs),
                             "ik_converged_fraction": conv / n_points})
            if track:
                for arm in ARMS:
                    trk.place(arm, paths[arm][n_r], rots[arm])
                worst = {a: [0.0, 0.0] for a in ARMS}
                n = len(paths[ARMS[0]])
                stop, done = "", 0.0
                try:
                    for i in range(n_r, n):
                        j = min(i + 1, n - 1)
                        for arm in ARMS:
                            trk.command(arm, paths[arm][j], rots[arm], (paths[arm][j] - paths[arm][i]) * p.rate_hz)
                        robot.step()
                        done = (i + 1 - n_r) / max(1, n - n_r)
                        for arm in ARMS:
                            pt, R = trk.tip(arm)
                            tilt = math.degrees(math.acos(float(np.clip(R[:, 2] @ rots[arm][:, 2], -1.0, 1.0))))
                            worst[arm][0] = max(worst[arm][0], vector_norm(pt - paths[arm][j]))
                            worst[arm][1] = max(worst[arm][1], tilt)
                except SafetyStop as exc:  # the empty arms ran into the mannequin (contact, issue 12)
                    stop = str(exc)
                for row in rows[-2:]:
                    row["track_max_error_m"], row["track_max_tilt_deg"] = worst[row["arm"]]
                    row["safety_stop"], row["tracked_fraction"] = stop, round(done, 3)
        finally:
            robot.close()
    return rows

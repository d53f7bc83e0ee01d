"""Configuration of the glove task: thresholds and gains with seed 000's values where it states them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from dressbot.control.wrench import WrenchEstimatorConfig
from dressbot.core.checks import check_positive
from dressbot.planning.image_planner import PlannerName

Perception = Literal["image", "ground_truth"]
RobotBackend = Literal["kinematic", "sim", "ros"]
Garment = Literal["reduced", "flex"]


@dataclass(frozen=True)
class ConditionsConfig:
    """Thresholds of ``conditions_check`` (seed 000 §III-C, §IV-B).

    Attributes:
        caught_force_n: end-effector force above which the garment is caught (paper: 5 N).
        folded_angle_deg: angle between garment and body component above which it is folded [deg]
            (paper: "a threshold", no value). Chosen: 10 deg, from the mechanics: a fold starts to
            resist pulling at ``atan(fold_tolerance_m / palm length)`` = atan(10 mm / 105 mm) = 5.4 deg
            (``GloveModel.resistance_n``), plus ~5 deg for the error of the perceived palm axis. The
            earlier 20 deg left gloves caught by 15-20 deg folds with no valid action (docs/glove.md
            has the sensitivity: 8/10/15/20 deg).
        aligned_tol_m: base-to-base alignment counted as reached within this distance [m] (chosen).
    """

    caught_force_n: float = 5.0
    folded_angle_deg: float = 10.0
    aligned_tol_m: float = 0.02


@dataclass(frozen=True)
class ControlConfig:
    """Controller gains and rates of the primitives (seed 000 eqs. (1)-(4)).

    Attributes:
        rate_hz: control rate [Hz].
        k_position_per_s: diagonal of K in eq. (1) [1/s].
        pull_speed_m_s: constant Cartesian speed of the pulling waypoints [m/s].
        approach_speed_m_s: speed of the grasp/regrasp approach motions [m/s].
        grasp_time_s: time to close or open a gripper [s].
        k_angle_position_per_s: eq. (2) x, y gains [1/s].
        k_angle_force_m_per_ns: eq. (2) z gain [m/(N s)].
        angle_force_n: f_z,d of eq. (2) (small stretching force; paper: "small") [N].
        k_vision_per_s: K1 of eq. (4) [1/s].
        k_force_m_per_ns: K2 of eq. (4) [m/(N s)].
        tension_force_n: |f_d,z| of eq. (4) (paper §IV-D: 4 N; right +, left -) [N].
        max_speed_m_s: Cartesian speed limit of every primitive [m/s].
        waypoint_tol_m: PBVS switches to the next waypoint within this distance [m].
        primitive_timeout_s: a primitive that has not finished by then stops [s].
        k_orientation_per_s: gain of the rotational term holding each gripper's start orientation in
            eqs. (1)-(4) [1/s] (the paper's primitives keep the orientation constant).
        pinv_damping: largest damping of the pseudo-inverse ``J^+`` of eq. (3) near singularities.
        feature_rate_hz: rate of the rendered frames eq. (4)'s visual feature is segmented from [Hz]
            (the paper's RealSense runs at 30 Hz; our choice 5 Hz: one 240 x 180 RGB-D render plus the
            segmentation of one paint costs ~25 ms here, and the glove trial must stay >= 10x real time;
            at the 0.05 m/s speed cap the opening moves <= 10 mm between frames).
    """

    rate_hz: float = 50.0
    k_position_per_s: float = 2.0
    pull_speed_m_s: float = 0.02
    approach_speed_m_s: float = 0.15
    grasp_time_s: float = 0.5
    k_angle_position_per_s: float = 1.5
    k_angle_force_m_per_ns: float = 0.004
    angle_force_n: float = 2.0
    k_vision_per_s: float = 1.2
    k_force_m_per_ns: float = 0.006
    tension_force_n: float = 4.0
    max_speed_m_s: float = 0.05
    waypoint_tol_m: float = 0.008
    primitive_timeout_s: float = 25.0
    k_orientation_per_s: float = 2.0
    pinv_damping: float = 0.02
    feature_rate_hz: float = 5.0

    def validate(self) -> None:
        check_positive(self.rate_hz, "ControlConfig.rate_hz")


@dataclass(frozen=True)
class RobotModelConfig:
    """The robot's limits and sensing, and the tracking imperfections of the kinematic ablation.

    Attributes:
        velocity_gain_sigma: per-trial, per-arm relative error of velocity tracking [-] (Baxter's
            joint velocity control tracks commands to roughly +-10 %; chosen 0.08). Kinematic backend only
            (``KinematicTracking.velocity_gain_sigma``); on MuJoCo the servos make their own errors.
        velocity_noise_rad_s: white noise on each executed joint velocity [rad/s], kinematic backend only.
            Chosen as the former 2 mm/s of grasp-point velocity noise per axis divided by the arms' rms
            lever arm ``sqrt(tr(J_v J_v^T) / 3)`` = 0.68-0.71 m at the glove's start configuration.
        deadband_n: deadband filter on the force estimate (seed 000 §III-D) [N]; the estimate itself is
            the Baxter-style joint-torque estimate of ``control.wrench`` on both backends.
        safety_force_n: force at which the safety monitor stops the robot (baseline 1's criterion, 15 N).
        joint_friction_nm: joint friction the wrench estimate does not model [N m]
            (``WrenchEstimatorConfig.friction_nm``); ``None`` (default): Baxter's own value, 0
            (``robots.baxter.BAXTER_UNMODELLED_JOINT_FRICTION_NM``, where the reason is written down); 0.2 N m,
            the former value, reads 1.0-1.7 N at the grasp while the arm moves and is a sensitivity
            (docs/glove.md).
    """

    velocity_gain_sigma: float = 0.08
    velocity_noise_rad_s: float = 0.0029
    deadband_n: float = 0.5
    safety_force_n: float = 15.0
    joint_friction_nm: float | None = None

    def wrench(self) -> WrenchEstimatorConfig:
        """The wrench estimate's sensor model on either backend (and a served robot)."""
        return WrenchEstimatorConfig(deadband_n=self.deadband_n, friction_nm=self.joint_friction_nm)


@dataclass(frozen=True)
class PlannerConfig:
    """Image-space planner of the base-to-tip primitive (seed 000 §III-D).

    Attributes:
        planner: ``"BiRRTstar"`` (the compiled bidirectional RRT* of ``planning/birrt_star.py``) or an
            OMPL planner.
        iterations: budget to find a first exact path [planner iterations]; the paper gives none. An
            opening object straddling a finger near the knuckles moves in a channel a few pixels wide,
            where AORRTC (OMPL 2.0.1) needed up to ~20000 iterations (RRTConnect ~1500) on the recorded
            Table I problems; BiRRTstar needs at most a few hundred there, and gives up on an enclosed
            goal after the full budget (~60 ms).
        refine_iterations: iterations of the path optimisation after the first exact path; 3000 find
            the shortest path's homotopy class on every recorded glove problem
            (``benchmarks/bench_planner.py``), 1500 missed it on one (5.8 % longer).
    """

    # AORRTC with its 1500 refinement iterations stays the glove's default until Table I, Fig. 4 and Fig. 5
    # are re-measured with BiRRTstar (the numbers in docs/glove.md were measured with AORRTC); BiRRTstar
    # with 3000 refinement iterations is the faster, near-optimal choice (benchmarks/bench_planner.py)
    planner: PlannerName = "AORRTC"
    iterations: int = 20000
    refine_iterations: int = 1500
    range_px: float = 25.0
    opening_offset_px: float = 0.0  # 0: from the glove finger opening radius projected to the image
    margin_px: float = 1.0
    validity_resolution: float = 0.004


@dataclass(frozen=True)
class GloveTaskConfig:
    """Everything a glove trial needs besides the seed."""

    conditions: ConditionsConfig = field(default_factory=ConditionsConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    robot: RobotModelConfig = field(default_factory=RobotModelConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    perception: Perception = "image"
    #: "sim": Baxter in a dressbot.sim world (MujocoRobot); "kinematic": the kinematic ablation
    #: (KinematicRobot); both through the same task code (tasks/glove/backend.py)
    robot_backend: RobotBackend = "sim"
    max_primitives: int = 20
    success_tol_m: float = 0.025
    #: the glove's stretch stiffness between the wrist opening and a grasp, as its catalogue states it
    #: (``GloveParams.palm_axial_stiffness_n_per_m``'s nominal value, not drawn per glove) [N/m]: the robot
    #: reads how far the held cuff trails its grasps from the pull it senses (``GloveWorld.held_opening``);
    #: 0 disables the correction (the fifth session's proprioceptive opening at the grasps' midpoint)
    nominal_glove_stiffness_n_per_m: float = 600.0
    baseline2_max_backtracks: int = 10
    baseline2_backtrack_m: float = 0.03
    image_width: int = 480
    image_height: int = 360
    render_scale: float = 0.5
    baseline2_check_hz: float = 2.0
    #: the hand's geoms collide with the robot (gripper-hand contact enters the joint torques, the wrench
    #: estimate and the safety monitor); False: visual only (the ablation before issue 12)
    hand_collisions: bool = True
    #: the world's glove: "reduced" (the reduced-order ``GloveCoupling``) or "flex" (MuJoCo flex cloth,
    #: ``garments.flex.glove.FlexGloveCoupling``; docs/cloth.md)
    garment: Garment = "reduced"

"""The seed 001 pipeline: learn DMPs from a demonstration, generalise to a new posture, execute, detect.

Workflow (seed 001, Fig. 3): teaching phase -> "Learn Trajectory" (six position DMPs, one per axis
per arm, on the clothing part) -> testing phase: the mannequin's posture changes, the Kinect gives the
wrist and shoulder points, the DMP start and goal move with them ("DMP Generalization"), the robot
reaches the fingers with a plain position controller and runs the DMP clothing trajectory; the
orientation is kept as taught (or, as an option, generalised with a quaternion DMP).

This module holds the scenario, "Learn Trajectory" and the generalised plan; the robot runs of the
teaching and testing phases (on either backend, through the robot protocol) are in
:mod:`dressbot.tasks.tshirt.execution`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dressbot.control.weighted_resolved_rate import WeightedResolvedRate
from dressbot.core.checks import check_choice
from dressbot.core.transforms import matrices_from_quats, matrix_from_quat, quat_from_matrix
from dressbot.garments.tshirt import TShirtParams
from dressbot.planning.dmp import DMPParams, PositionDMP, QuaternionDMP
from dressbot.tasks.tshirt.kinect import KinectParams
from dressbot.tasks.tshirt.mannequin import ARMS, MannequinParams
from dressbot.tasks.tshirt.teach import TeachParams, reach_path
from dressbot.tasks.tshirt.trajectory import Demonstration

F64 = NDArray[np.float64]

OrientationMode = Literal["demo", "quaternion_dmp"]
#: the world's T-shirt model (``TShirtScenario.garment_model``, ``tshirt run|bench --garment``)
GarmentModel = Literal["reduced", "flex"]
GARMENT_MODELS = ("reduced", "flex")


@dataclass(frozen=True)
class ForceSensorParams:
    """Baxter endpoint force estimate (from joint torques; seed 001 §6: "raw forces were very noisy").

    The estimate itself (joint-torque noise, damped pseudo-inverse) is the robot's
    (:class:`dressbot.control.wrench.WrenchEstimatorConfig` defaults, on both backends).

    Attributes:
        median_window: seed 001's median filter length [samples] (paper gives none; 15 = 0.15 s).
    """

    median_window: int = 15


def default_tracking() -> WeightedResolvedRate:
    """The grippers' task-space tracker: gains 5/s (position) and 3/s (orientation), orientation rows
    weighted 0.5 (the position is tracked first), angular speed cap 0.5 rad/s."""
    return WeightedResolvedRate(gain_per_s=(5.0, 5.0, 5.0, 3.0, 3.0, 3.0), weights=(1.0, 1.0, 1.0, 0.5, 0.5, 0.5),
                                max_angular_speed_rad_s=0.5)


def default_dmp() -> DMPParams:
    """The T-shirt's DMPs: weights by locally weighted regression (seed 001 §3.1: the DMP "uses Locally
    Weighted Regression (LWR) techniques"; eq. (8) "Optimization methods such as LWR"); the other
    parameters are :class:`~dressbot.planning.dmp.DMPParams`' defaults."""
    return DMPParams(regression="lwr")


@dataclass(frozen=True)
class TShirtScenario:
    """One testing-phase scenario.

    Attributes:
        inclination_deg: mannequin arm inclination during the test [deg] (Fig. 4).
        demo_inclination_deg: inclination of the demonstrated posture [deg].
        demo_seed: seed of the (deterministic) teaching phase.
        orientation: ``"demo"`` (seed 001: keep the taught orientation) or ``"quaternion_dmp"``.
        reach_s: duration of the reaching part (position controller) [s].
        success_fraction: the ring must pass this fraction of the upper arm past the elbow on both arms
            (seed 001: the clothing part "reaches up to shoulder nearly").
        detector_threshold_n: if set, stop and back off when the filtered force exceeds it [N].
        back_off_m: retreat distance after a detection [m].
        back_off_s: retreat duration [s].
        rate_hz: control / sensing rate [Hz].
        inclination_jitter_deg: sigma of the actual arm inclination around the set one [deg] (the arms
            are re-placed on the stand each trial; assumed 1 deg).
        tracking: the controller both grippers track their plans with (seed 000 eq. (1), weighted).
        dmp: the DMPs' parameters (default :func:`default_dmp`: LWR, seed 001).
        garment_model: the world's T-shirt in the testing-phase trials: ``"reduced"`` (the reduced-order
            ``TShirtGarment``, default) or ``"flex"`` (MuJoCo flex sleeves, ``garments.flex.shirt``;
            docs/cloth.md). The demonstration is taught with the reduced-order shirt either way.
    """

    inclination_deg: float = 0.0
    demo_inclination_deg: float = 0.0
    demo_seed: int = 0
    orientation: OrientationMode = "demo"
    reach_s: float = 3.0
    success_fraction: float = 0.5
    detector_threshold_n: float | None = None
    back_off_m: float = 0.10
    back_off_s: float = 1.0
    rate_hz: float = 100.0
    inclination_jitter_deg: float = 1.0
    dmp: DMPParams = field(default_factory=default_dmp)
    garment: TShirtParams = field(default_factory=TShirtParams)
    sensor: ForceSensorParams = field(default_factory=ForceSensorParams)
    kinect: KinectParams = field(default_factory=KinectParams)
    mannequin: MannequinParams = field(default_factory=MannequinParams)
    teacher: TeachParams = field(default_factory=TeachParams)
    tracking: WeightedResolvedRate = field(default_factory=default_tracking)
    garment_model: GarmentModel = "reduced"

    def validate(self) -> None:
        check_choice(self.orientation, "orientation", ("demo", "quaternion_dmp"))
        check_choice(self.garment_model, "garment_model", GARMENT_MODELS)
        self.dmp.validate()
        self.garment.validate()


@dataclass
class LearnedSkill:
    """The output of "Learn Trajectory": per-arm position DMPs on the clothing part, the taught
    orientation profile and the demonstration's landmarks."""

    dmps: dict[str, PositionDMP]
    t_s: F64  # (n,) clothing-part times of the demonstration [s]
    q_demo: dict[str, F64]  # arm -> (n, 4) taught orientation
    landmarks: dict[str, dict[str, F64]]
    qdmps: dict[str, QuaternionDMP] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": "dressbot-tshirt-skill v1",
            "dmps": {a: d.to_dict() for a, d in self.dmps.items()},
            "t_s": self.t_s.tolist(),
            "q_demo": {a: q.tolist() for a, q in self.q_demo.items()},
            "landmarks": {a: {k: v.tolist() for k, v in lm.items()} for a, lm in self.landmarks.items()},
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], name: str = "skill file") -> LearnedSkill:
        """Inverse of :meth:`to_dict`; every field is validated (errors name ``name`` and the field)."""
        from dressbot.core.checks import check_array
        from dressbot.core.errors import InputError

        if not isinstance(data, dict) or data.get("format") != "dressbot-tshirt-skill v1":
            raise InputError(f"{name}: not a dressbot T-shirt skill (expected format 'dressbot-tshirt-skill v1')",
                             hint="create one with: dressbot tshirt learn demo.csv --out dmp.json")

        def table(d: Any, key: str, path: str) -> Any:
            if not isinstance(d, dict):
                raise InputError(f"{name}: {path}: expected a JSON object, got {type(d).__name__}")
            if key not in d:
                raise InputError(f"{name}: missing field {path}.{key}" if path else f"{name}: missing field {key}")
            return d[key]

        try:
            dmps = {a: PositionDMP.from_dict(table(table(data, "dmps", ""), a, "dmps"), f"dmps.{a}") for a in ARMS}
            for a, d in dmps.items():
                if d.x0_.shape != (3,):
                    raise InputError(f"dmps.{a}.x0: expected 3 values (x, y, z), got {d.x0_.shape[0]}")
            t = check_array(table(data, "t_s", ""), "t_s", shape=(None,))
            if t.shape[0] < 2 or np.any(np.diff(t) <= 0):
                raise InputError("t_s: expected at least two strictly increasing times")
            q = {a: check_array(table(table(data, "q_demo", ""), a, "q_demo"), f"q_demo.{a}", shape=(t.shape[0], 4))
                 for a in ARMS}
            lm = {a: {k: check_array(table(table(table(data, "landmarks", ""), a, "landmarks"), k, f"landmarks.{a}"),
                                     f"landmarks.{a}.{k}", shape=(3,))
                      for k in ("wrist", "shoulder")} for a in ARMS}
        except InputError as exc:
            msg = str(exc)
            raise InputError(msg if msg.startswith(f"{name}: ") else f"{name}: {msg}", hint=exc.hint) from None
        return cls(dmps, t, q, lm)


def load_skill(path: str | Path) -> LearnedSkill:
    """Read and validate a skill file written by ``dressbot tshirt learn`` (JSON).

    Raises:
        InputError: missing or unreadable file, not JSON, or a bad field (the message names the file and
            the field).
    """
    from dressbot.core.errors import InputError

    p = Path(path)
    hint = "create one with: dressbot tshirt learn demo.csv --out dmp.json"
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise InputError(f"{p}: no such skill file", hint=hint) from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read the skill file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a JSON skill file (not UTF-8 at byte {exc.start})", hint=hint) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", hint=hint) from None
    except RecursionError:
        raise InputError(f"{p}: not a skill file (JSON nested too deeply)", hint=hint) from None
    return LearnedSkill.from_dict(data, str(p))


def learn(demo: Demonstration, params: DMPParams | None = None, with_orientation: bool = False) -> LearnedSkill:
    """Seed 001 "Learn Trajectory": three DMPs (x, y, z) per arm on the clothing part (six in all)."""
    p = params if params is not None else default_dmp()
    t, P, Q = demo.clothing_part()
    dmps = {a: PositionDMP(p).fit(t, P[a]) for a in ARMS}
    qd = {a: QuaternionDMP(p).fit(t, P[a], Q[a]) for a in ARMS} if with_orientation else None
    return LearnedSkill(dmps, t, Q, demo.landmarks, qd)


class ReproductionError(NamedTuple):
    """How far one arm's DMP, rolled out with the taught start and goal, is from the recorded demonstration.

    Attributes:
        rms_m: RMS of the 3-D distance over the clothing part [m] (seed 001 Fig. 5's comparison).
        max_m: largest 3-D distance [m].
        forcing_rmse_m: RMSE of the fitted forcing term against eq. (6)'s target, per axis (3,) [m]
            (f has the unit of position: eq. (6) is a sum of positions).
    """

    rms_m: float
    max_m: float
    forcing_rmse_m: F64


def reproduction_error(skill: LearnedSkill, demo: Demonstration) -> dict[str, ReproductionError]:
    """Per arm: the learned DMP's rollout (taught start and goal, the demonstration's rate) against the
    recorded clothing part (noise included)."""
    t, P, _ = demo.clothing_part()
    dt = float(np.median(np.diff(t)))
    out: dict[str, ReproductionError] = {}
    for arm, d in skill.dmps.items():
        x = d.rollout(dt_s=dt).x
        n = min(len(x), len(t))
        err = np.linalg.norm(x[:n] - P[arm][:n], axis=1)
        out[arm] = ReproductionError(float(np.sqrt(np.mean(err**2))), float(np.max(err)),
                                     np.asarray(d.fit_rmse_, dtype=float))
    return out


def generalise_start_goal(
    skill: LearnedSkill, arm: str, landmarks: dict[str, dict[str, F64]]
) -> tuple[F64, F64]:
    """New DMP start and goal (seed 001: "change start and goal parameter of DMP system" from the
    perceived wrist and shoulder): the demonstration's start keeps its offset from the wrist, the goal
    its offset from the shoulder."""
    d = skill.dmps[arm]
    demo_lm, new_lm = skill.landmarks[arm], landmarks[arm]
    x0 = new_lm["wrist"] + (d.x0_ - demo_lm["wrist"])
    g = new_lm["shoulder"] + (d.g_ - demo_lm["shoulder"])
    return x0, g


def _rotation_between(u: F64, v: F64) -> F64:
    a = u / np.linalg.norm(u)
    b = v / np.linalg.norm(v)
    c = float(a @ b)
    w = np.cross(a, b)
    s = float(np.linalg.norm(w))
    if s < 1e-12:
        return np.eye(3)
    k = w / s
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    ang = math.atan2(s, c)
    return np.eye(3) + math.sin(ang) * Kx + (1 - math.cos(ang)) * Kx @ Kx


@dataclass
class Plan:
    """Commanded gripper-tip poses of one arm at the control rate (reach + clothing)."""

    t_s: F64
    p: F64  # (n, 3)
    approach: F64  # (n, 3) gripper approach axis (ring normal)
    clothing_start_s: float
    q: F64 | None = None  # (n, 4) full commanded orientation (w, x, y, z)


def plan_arm(
    skill: LearnedSkill, arm: str, landmarks: dict[str, dict[str, F64]], scenario: TShirtScenario, home: F64
) -> Plan:
    """Reach (minimum-jerk position control from home to in front of the DMP start, then a straight
    approach along the gripper axis; :func:`~dressbot.tasks.tshirt.teach.reach_path`) then the DMP."""
    dt = 1.0 / scenario.rate_hz
    x0, g = generalise_start_goal(skill, arm, landmarks)
    roll = skill.dmps[arm].rollout(x0=x0, g=g, dt_s=dt)
    n_r = int(round(scenario.reach_s * scenario.rate_hz))
    t_r = np.arange(n_r) * dt
    # orientation: taught profile resampled on the DMP time base (seed 001), or a quaternion DMP
    idx = np.clip(np.searchsorted(skill.t_s, roll.t_s), 0, len(skill.t_s) - 1)
    q = skill.q_demo[arm][idx]
    if scenario.orientation == "quaternion_dmp":
        if skill.qdmps is None:
            skill.qdmps = {}
        if arm not in skill.qdmps:
            # only the orientation part is used; positions come from the position DMP (learned once)
            skill.qdmps[arm] = QuaternionDMP(scenario.dmp).fit(skill.t_s, np.zeros((len(skill.t_s), 3)),
                                                               skill.q_demo[arm])
        qd = skill.qdmps[arm]
        demo_dir = skill.landmarks[arm]["shoulder"] - skill.landmarks[arm]["wrist"]
        new_dir = landmarks[arm]["shoulder"] - landmarks[arm]["wrist"]
        R = _rotation_between(demo_dir, new_dir)
        q0 = quat_from_matrix(R @ matrix_from_quat(qd.q0_))
        qg = quat_from_matrix(R @ matrix_from_quat(qd.qg_))
        _, _, qq = qd.rollout(p0=x0, q0=q0, pg=g, qg=qg, dt_s=dt)
        k = np.clip(np.arange(len(roll.t_s)), 0, len(qq) - 1)
        q = qq[k]
    approach = np.ascontiguousarray(matrices_from_quats(q)[:, :, 2])  # as the stacked columns were
    # reach (plain position control): to a point in front of the DMP start, then along the approach axis
    reach: F64 = reach_path(home, x0, approach[0], n_r)
    t = np.r_[t_r, scenario.reach_s + roll.t_s]
    return Plan(t, np.vstack([reach, roll.x]), np.vstack([np.repeat(approach[:1], n_r, 0), approach]),
                scenario.reach_s, np.vstack([np.repeat(q[:1], n_r, 0), q]))


@dataclass
class TrialOutcome:
    """Everything one trial produced (the runner's TrialResult is built from it)."""

    success: bool
    outcome: dict[str, str]  # arm -> final armhole state / "success"
    depth_m: dict[str, float]
    t_s: F64  # (n,) from the clothing start [s]
    force_norm_n: dict[str, F64]  # arm -> (n,) filtered force norm [N]
    force_true_n: dict[str, F64]  # arm -> (n,) true force norm [N]
    failure_onset_s: float | None  # from the clothing start [s]
    detected_s: float | None
    events: list[tuple[float, str, str]]
    landmark_error_m: float
    calibration_rms_m: float
    p_tip: dict[str, F64]  # arm -> (n, 3) executed tip positions during the clothing part [m]
    tracking_error_m: float = 0.0  # largest commanded-vs-actual tip distance during the clothing part [m]
    robot: str = "sim"  # the backend that ran the trial
    #: a flex T-shirt's record (``{"vertices", "cloth_real_time_factor", "diverged"}``); {} for the reduced one
    flex: dict[str, Any] = field(default_factory=dict)

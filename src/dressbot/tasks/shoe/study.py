"""The simulated user study of seed 002 (§IV): 12 participants, 2 groups, 2 modalities, 5 trials of 2 shoes.

Protocol (§IV-B, §IV-C):

1. *Preparation, per participant* (one job each, in parallel): every utterance the participant needs is
   synthesised once with espeak-ng in their voice, mixed with room noise at their SNR in ``renditions``
   independent draws, and recognised by the real recogniser (the trials replay these results, so the
   cost of speech recognition is paid once per run, not per trial). Group 2 then personalises the robot:
   pointing calibration (Algorithm 1) and one delivery with position adjustment (Algorithm 2); both are
   stored in the run's SQLite profile store.
2. *Trials*: for each participant, each modality (speech only; pointing + speech) in the participant's
   counterbalanced order, 5 trials; in each trial the blue and then the green shoe are requested,
   delivered and released. Group 2's sessions load their stored profile; group 1 uses the defaults
   (A = 1, B = 0, d_xy = 0.4 m, d_z = 0.5 m). The robot is the simulated WAM in MuJoCo (``robot="sim"``,
   default) or the kinematic WAM (``robot="kinematic"``), both behind the robot protocol and driven by the
   same :class:`~dressbot.tasks.shoe.motion.ShoeMotion`; one backend per worker process, reset before
   every trial. A delivery counts only if the gripper reported holding a shoe when it released it at the
   foot and (simulator truth, the named oracle ``carried_shoe``) that shoe was the requested one.
3. *Metrics*: task success S_i = N_i / 2 (eq. (11)), completion time (the session's simulated clock:
   reaction times, utterances, recogniser latency, robot speech and motion, foot movements), number of
   corrections (wrong shoe grasped and requested again); per-participant means per modality enter a
   mixed ANOVA (between: group, within: modality; pingouin).
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dressbot.core.errors import SafetyStop
from dressbot.core.io import write_json
from dressbot.core.rng import substream
from dressbot.experiments.over_studies import distributions, fmt
from dressbot.experiments.runner import TrialResult, TrialSpec, keep_pools, run_trials, write_table
from dressbot.sim.interfaces import GraspStatus
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.participants import (
    ORDINARY_LEVELS,
    PERSONALIZATION_UTTERANCES,
    TASK_UTTERANCES,
    Participant,
    SimulatedUser,
    make_participants,
)

log = logging.getLogger(__name__)

#: the paper's numbers (§V)
PAPER = {
    "success_rate": 0.975,
    "corrections_reduction": 0.792,
    "pointing_time_reduction": 0.233,
    "group1_pointing_slower": 0.242,
    "anova_corrections_modality": (5.022, 0.049),
    "anova_corrections_group": (10.011, 0.01),
    "anova_time_group": (4.945, 0.05),
}


@dataclass(frozen=True)
class StudyProfile:
    """Size of a study run.

    Attributes:
        participants: number of participants (even; half per group).
        trials: trials per modality per participant (paper: 5).
        renditions: noisy renditions per utterance and participant.
        robot: ``"sim"`` (the WAM in the MuJoCo scene: IK per directional point, joint-space moves,
            welded grasp) or ``"kinematic"`` (the same moves on the kinematic WAM, ideal joint tracking,
            the shoes as rigid grasp points); shoe positions from one rendered Kinect 1 frame per run.
        shoe: how the foot goes into the shoe: ``"geometric"`` (``tasks.shoe.shoe_fit``, the default: the
            shoe hangs at rest on its ribbon, the insertion is geometry) or ``"mujoco"`` (with ``robot``
            ``"sim"`` only: the shoe hangs from the gripper by its ribbon in MuJoCo and the foot is pushed
            in there, ``tasks.shoe.hanging_shoe``).
    """

    participants: int = 12
    trials: int = 5
    renditions: int = 4
    robot: str = "sim"
    shoe: str = "geometric"


PROFILES: dict[str, StudyProfile] = {
    "tiny": StudyProfile(participants=2, trials=1, renditions=1),
    # quick: 1 rendition per utterance and effort level (3 before issue 16) and the kinematic WAM (sim
    # before), to keep the quick profile's cost: the near-miss phrases, the 2e trials and the wrong picks
    # of eye-fingertip pointers would have made the MuJoCo quick study ~1.6x slower (docs/shoe.md). It is
    # also the size of each study of `--studies N`. `--robot sim` or the full profile run the MuJoCo WAM.
    "quick": StudyProfile(participants=12, trials=5, renditions=1, robot="kinematic"),
    "full": StudyProfile(participants=12, trials=5, renditions=6),
}


def _prepare(spec: TrialSpec) -> TrialResult:
    """Job 1: utterance bank and (group 2) personalisation of one participant."""
    from dressbot.hri.speech import shared_recognizer
    from dressbot.tasks.shoe.session import AssistantSession
    from dressbot.usermodel.store import ProfileStore

    p = Participant.from_dict(spec.params["participant"])
    utts = TASK_UTTERANCES + (PERSONALIZATION_UTTERANCES if p.group == 2 else ())
    from dressbot.tasks.shoe.participants import build_bank

    bank = build_bank(p, utts, int(spec.params["renditions"]), shared_recognizer())
    metrics: dict[str, Any] = {"bank": bank}
    first = [tag == _tag_of(text) for text in utts for tag, _ in bank[text][0]]
    metrics["recognition_accuracy"] = float(np.mean(first))
    metrics["recognition_accuracy_repeat"] = float(np.mean(
        [tag == _tag_of(text) for text in utts for tag, _ in bank[text][ORDINARY_LEVELS - 1]]))
    distract = [t for t in bank if t not in utts]
    metrics["distractor_accept_rate"] = float(np.mean(
        [tag is not None for t in distract for tag, _ in bank[t][0]])) if distract else float("nan")
    if p.group == 2:
        cfg = trial_config(spec.params)
        store = ProfileStore(spec.params["store"])
        store.delete(p.name, "shoe")
        backend, shoes = _session_backend(spec, cfg)
        user = SimulatedUser(p, bank, cfg, substream(p.seed, "personalisation"), tracker_seed=p.seed)
        if spec.params.get("shoe", "geometric") == "mujoco":
            hang_for_participant(backend, user, spec.seed)
        session = AssistantSession(cfg, robot=backend.motion, shoes=shoes, store=store, user=p.name)
        calibrated = user.calibrate(session)
        # one delivery of the blue shoe, adjusting the position before "that's ok"
        user.stats.utterances = 0
        for _ in range(40):
            st = session.state.value
            if st in ("follow", "wait_finish"):
                user.adjust(session)
                break
            if not session.fsm.started:
                user.say(session, "begin")
            elif session.fsm.holding != "blue":
                user.select(session, "blue", "speech")
            elif st == "wait_posture":
                user.pass_time(session, user.LEG_MOVE_S, leg_to=1.0)
            else:
                user.say(session, "dress me")
        for _ in range(4):
            if session.state.value != "wait_finish":
                break
            user.say(session, "that's ok")
        prof = session.profile
        metrics.update(calibrated=calibrated, adjusted=prof.adjusted, A=prof.calibration.a,
                       B_rad=prof.calibration.b_rad, elev_A=prof.calibration.elev_a,
                       elev_B_rad=prof.calibration.elev_b_rad, d_xy_m=prof.offset.d_xy_m, d_z_m=prof.offset.d_z_m,
                       personalisation_time_s=session.clock_s)
    return TrialResult(success=True, time_s=0.0, metrics=metrics)


def trial_config(params: dict[str, Any] | None = None) -> AssistConfig:
    """The assistant's configuration in a study trial: the paper's protocol (no read-back, issue 15); with
    the MuJoCo shoe model (``params["shoe"] == "mujoco"``) the markers stand on the hanging clogs' loops
    (``hanging_shoe.hanging_config``)."""
    cfg = AssistConfig(confirm_motion=False)
    if (params or {}).get("shoe", "geometric") == "mujoco":
        from dressbot.tasks.shoe.hanging_shoe import hanging_config

        cfg = hanging_config(cfg)
    return cfg


def _shoes(spec: TrialSpec) -> dict[str, np.ndarray] | None:
    got = spec.params.get("shoes")
    return {c: np.asarray(v, dtype=float) for c, v in got.items()} if got else None


def locate_shoes(config: AssistConfig | None = None) -> tuple[dict[str, list[float]], str]:
    """Grasp points of the four shoes from the HSV recogniser on a rendered Kinect 1 frame (§II-C6).

    The platform does not change between trials (every trial starts with all four shoes), so one frame
    per run serves every request. Falls back to the configured positions when rendering is unavailable.

    Returns:
        (colour -> [x, y, z] robot frame [m], ``"hsv_kinect1"`` or ``"config"``)
    """
    cfg = config or AssistConfig()
    try:
        from dressbot.perception.shoes import ShoeRecognitionConfig, available_shoes, recognize_markers
        from dressbot.tasks.shoe.backends import settled_scene

        scene, robot = settled_scene(cfg)
        cam = robot.sim.world.camera("kinect1")
        rc = ShoeRecognitionConfig(platform_h_m=cfg.scene.platform_h_m, marker_height_m=cfg.scene.ribbon_height_m)
        det = available_shoes(recognize_markers(cam.rgb(), cam.depth(), cam.K, scene.T_robot_camera("kinect1"), rc))
        robot.close()
        if set(det) == set(cfg.scene.colors):
            return {c: [float(v) for v in p] for c, p in det.items()}, "hsv_kinect1"
        log.warning("shoe study: HSV found only %s; using the configured positions", sorted(det))
    except Exception as exc:  # no OpenGL: the study still runs on the configured geometry
        log.warning("shoe study: could not render Kinect 1 (%s); using the configured shoe positions", exc)
    return {c: list(p) for c, p in cfg.scene.shoe_positions().items()}, "config"


#: robot backends of this worker process: built once, reset before every trial
_BACKENDS: dict[str, Any] = {}
#: physics timestep and control period of the study's robots [s] (chosen for speed: joint position
#: servos stay stable at 4 ms; the 50 Hz control period is 5x the Kinect 2 rate)
SIM_TIMESTEP_S = 0.004
SIM_CONTROL_PERIOD_S = 0.02


def study_backend(robot: str, config: AssistConfig, seed: int | None = None) -> Any:
    """This process's ``robot`` backend (``"sim"``/``"kinematic"``), reset to the start of a trial (with
    ``seed``: its noise streams restarted from the trial's seed)."""
    from dressbot.tasks.shoe.backends import make_backend, robot_choice

    kind = robot_choice(robot)
    if kind not in _BACKENDS:
        _BACKENDS[kind] = make_backend(kind, config, timestep_s=SIM_TIMESTEP_S, control_period_s=SIM_CONTROL_PERIOD_S)
    backend = _BACKENDS[kind]
    backend.reset(seed)
    return backend


def _session_backend(spec: TrialSpec, cfg: AssistConfig) -> tuple[Any, Any]:
    """(backend, shoes) for a session: the spec's WAM and the run's shoe positions."""
    return study_backend(spec.params.get("robot", "sim"), cfg, spec.seed), _shoes(spec)


def _cell(group: int, calibration: str) -> str:
    """Group label of a trial: "1", "2" (Algorithm 1) or "2e" (group 2 with the elevation extension)."""
    return "2e" if group == 2 and calibration == "elevation" else str(group)


def _tag_of(text: str) -> str:
    from dressbot.hri.grammar import UTTERANCES

    return UTTERANCES[text]


#: the shoes every trial requests, in order (§IV-B)
REQUESTED_SHOES = ("blue", "green")


@dataclass
class ShoeTrial:
    """One study trial, set up (:func:`set_up_trial`): the participant, the WAM backend (reset), the
    assistant session and the scripted participant."""

    participant: Participant
    modality: str
    calibration: str
    backend: Any
    motion: Any
    session: Any
    user: SimulatedUser


@dataclass
class ShoeRun:
    """What the controller (:func:`run_controller`) did so far: shoes delivered, deliveries the gripper
    did not carry, the safety stop (empty: none), the shoe being requested now, and whether it ended."""

    delivered: int = 0
    not_held: int = 0
    safety_stop: str = ""
    requested: str | None = None
    finished: bool = False


def set_up_trial(spec: TrialSpec, backend: Any = None) -> ShoeTrial:
    """Set-up of one study trial: the participant, their bank, the profile (group 2), the WAM (the
    process's backend, or ``backend``; reset), the session and the scripted participant."""
    from dressbot.tasks.shoe.session import AssistantSession
    from dressbot.usermodel.store import ProfileStore

    p = Participant.from_dict(spec.params["participant"])
    bank = {k: [[(t, float(d)) for t, d in lv] for lv in v] for k, v in spec.params["bank"].items()}
    modality = spec.method
    cfg = trial_config(spec.params)
    store = ProfileStore(spec.params["store"]) if p.group == 2 else None
    if backend is None:
        backend, shoes = _session_backend(spec, cfg)
    else:
        backend.reset(spec.seed)
        shoes = _shoes(spec)
    rng = substream(spec.seed, "participant_behaviour")
    user = SimulatedUser(p, bank, cfg, rng, tracker_seed=spec.seed)
    if spec.params.get("shoe", "geometric") == "mujoco":
        hang_for_participant(backend, user, spec.seed)
    motion = backend.motion
    session = AssistantSession(cfg, robot=motion, shoes=shoes, store=store,
                               user=p.name if store is not None else None)
    calibration = str(spec.params.get("calibration", "paper"))
    if calibration == "elevation":  # the labelled extension beyond the paper: same samples, elevation on
        from dataclasses import replace

        session.profile = replace(session.profile, calibration=replace(session.profile.calibration,
                                                                       use_elevation=True))
    return ShoeTrial(p, modality, calibration, backend, motion, session, user)


def hang_for_participant(backend: Any, user: SimulatedUser, seed: int | None = None) -> None:
    """The MuJoCo shoe model for this participant: the backend's shoes hang on their ribbons, sized for the
    participant's foot, with that foot as the scene's mocap foot; the participant then pushes the foot in
    there (``SimulatedUser.foot_in_world``). The backend is reset with ``seed`` afterwards.

    Raises:
        InputError: the backend has no MuJoCo world (``--shoe mujoco`` needs ``--robot sim``).
    """
    from dressbot.core.errors import InputError
    from dressbot.tasks.shoe.scene import HangingShoes
    from dressbot.tasks.shoe.shoe_fit import Shoe

    if not hasattr(backend, "fit_hanging_shoes"):
        raise InputError(f"the MuJoCo shoe model needs the MuJoCo WAM (--robot sim), not {backend.name}")
    cap = user.body.foot_capsule("right", user.q)
    length = float(np.linalg.norm(np.asarray(cap.tip) - np.asarray(cap.base)))
    backend.fit_hanging_shoes(HangingShoes(Shoe.for_foot(length, cap.radius_m), length, cap.radius_m), user.config)
    backend.reset(seed)
    user.foot_in_world = backend.push_foot_in


def run_controller(trial: ShoeTrial, run: ShoeRun | None = None) -> ShoeRun:
    """The trial's dialogue: the scripted participant asks for each shoe of :data:`REQUESTED_SHOES` and
    the assistant's state machine serves it (the WAM moves inside the session); ``run`` is updated as
    it goes (the env reads it)."""
    run = run if run is not None else ShoeRun()
    session, user, motion, modality = trial.session, trial.user, trial.motion, trial.modality
    for shoe in REQUESTED_SHOES:
        run.requested = shoe
        try:
            ok = user.deliver(session, shoe, modality)
        except SafetyStop as exc:  # the robot's monitor stopped the arm (e.g. contact): the trial ends here
            run.safety_stop = str(exc)
            break
        held = bool(motion.releases) and motion.releases[-1] is GraspStatus.HOLDING  # the gripper's report
        if ok and (not held or motion.released_bodies[-1] != shoe):  # released_bodies: the oracle's truth
            ok = False  # the gripper did not carry this shoe to the foot
            run.not_held += 1
        run.delivered += int(ok)
    run.requested = None
    run.finished = True
    return run


def evaluate_trial(trial: ShoeTrial, run: ShoeRun) -> TrialResult:
    """The trial's result: success (both shoes on), S_i (eq. (11)), time and the study's counters."""
    p, session, user, motion, backend = trial.participant, trial.session, trial.user, trial.motion, trial.backend
    calibration, modality = trial.calibration, trial.modality
    delivered, not_held, safety_stop = run.delivered, run.not_held, run.safety_stop
    s_i = delivered / 2.0  # seed 002, eq. (11)
    return TrialResult(
        success=delivered == 2,
        time_s=session.clock_s,
        events=session.log.events[-200:],
        metrics={
            "S_i": s_i, "delivered": delivered, "dropped": user.stats.dropped,
            "calibration_mode": calibration, "cell": _cell(p.group, calibration),
            "fit_outcomes": list(user.outcomes),
            "near_misses": user.stats.near_misses, "out_of_grammar": user.stats.out_of_grammar,
            "repetitions": user.stats.repetitions, "false_accepts": user.stats.false_accepts,
            "wrong_command_accepts": user.stats.wrong_command_accepts, "reprompts": user.stats.reprompts,
            "false_accept_confirmations": user.stats.false_accept_confirmations,
            "pointing_failed": sum(1 for _, k, _ in session.log.events if k == "pointing_failed"),
            "corrections": user.stats.corrections, "utterances": user.stats.utterances,
            "rejected": session.log.rejected_inputs, "inconsistent": session.log.inconsistent_inputs,
            "group": p.group, "participant": p.name, "modality": modality,
            "calibrated": session.profile.calibrated, "adjusted": session.profile.adjusted,
            "robot": backend.name, "not_held": not_held,
            "robot_motion_s": motion.motion_time_s,
            "tracking_error_max_m": float(max(motion.tracking_errors_m or [float("nan")])),
            "ik_calls": motion.ik_calls, "ik_fallbacks": motion.ik_fallbacks,
            "missed_grasps": sum(g is not GraspStatus.HOLDING for g in motion.grasps),
            "safety_stop": safety_stop,
        },
    )


def _trial(spec: TrialSpec) -> TrialResult:
    """Job 2: one trial (two shoes) of one participant in one modality."""
    trial = set_up_trial(spec)
    return evaluate_trial(trial, run_controller(trial))


#: one study trial from its spec (the runner's entry point; the report re-runs trials with it)
trial_fn = _trial


#: how the foot goes into the shoe (:attr:`StudyProfile.shoe`)
SHOE_MODELS = ("geometric", "mujoco")


def _profile(profile: str, robot: str | None, shoe: str | None = None) -> StudyProfile:
    from dataclasses import replace

    from dressbot.core.checks import check_choice
    from dressbot.core.errors import InputError
    from dressbot.tasks.shoe.backends import robot_choice

    prof = PROFILES[profile]
    if robot is not None:
        prof = replace(prof, robot=robot_choice(robot))
    if shoe is not None:
        prof = replace(prof, shoe=check_choice(shoe, "shoe", SHOE_MODELS))
    if prof.shoe == "mujoco" and prof.robot != "sim":
        raise InputError(f"--shoe mujoco hangs the shoe in the MuJoCo world: it needs --robot sim, not {prof.robot}")
    return prof


def _locate_shoes(prof: StudyProfile) -> tuple[dict[str, list[float]], str]:
    """:func:`locate_shoes` in the scene of the profile's shoe model (the hanging clogs' markers stand
    higher, ``hanging_shoe.hanging_config``)."""
    if prof.shoe == "geometric":
        return locate_shoes()
    return locate_shoes(trial_config(_shoe_param(prof)))


def _shoe_param(prof: StudyProfile) -> dict[str, str]:
    """The trial parameter of a non-default shoe model (none for the default, so its records do not change)."""
    return {} if prof.shoe == "geometric" else {"shoe": prof.shoe}


def _run_seeds(out: Path, prof: StudyProfile, seeds: Sequence[int], shoes: dict[str, list[float]],
               n_workers: int | None, progress: bool,
               ) -> dict[int, tuple[list[dict[str, Any]], list[Participant], dict[int, dict[str, Any]]]]:
    """Every study seed's preparation jobs in one parallel run, then every trial in one run.

    Each study seed is a new set of participants with its own profile store. Group 2's pointing trials
    run twice with the same trial seeds: with Algorithm 1 as written, and with the labelled elevation
    extension (cell "2e"), on the same calibration samples.

    Returns:
        seed -> (trial records, participants, preparation metrics by participant id)
    """
    people = {sd: make_participants(sd, prof.participants) for sd in seeds}
    stores = {sd: str(out / (f"profiles-{sd}.sqlite3" if len(seeds) > 1 else "profiles.sqlite3")) for sd in seeds}
    prep_specs = [TrialSpec("shoe.prepare", "bank", p.seed,
                            {"participant": p.to_dict(), "renditions": prof.renditions, "store": stores[sd],
                             "shoes": shoes, "robot": prof.robot, "study_seed": sd, **_shoe_param(prof)})
                  for sd in seeds for p in people[sd]]
    prep = run_trials(_prepare, prep_specs, stream_path=out / "prepare.jsonl", n_workers=n_workers,
                      desc="shoe: voices+profiles", progress=progress)
    banks: dict[int, dict[int, dict[str, Any]]] = {sd: {} for sd in seeds}
    for r in prep:
        banks[int(r["params"]["study_seed"])][int(r["params"]["participant"]["pid"])] = r["metrics"]
    # the elevation extension's trials (cell "2e") adjust their own copy of the calibrated profiles, so the
    # two calibrations of group 2 never see each other's saved adjustments
    from dressbot.usermodel.store import ProfileStore

    stores_e = {sd: str(Path(stores[sd]).with_suffix(".elevation.sqlite3")) for sd in seeds}
    for sd in seeds:
        # a resumed study keeps the copy its earlier trials adjusted. The test is per study seed: with
        # "the stream exists" (before), every batch of `run_studies` after the first found trials.jsonl
        # and made no copy, so its 2e trials ran on an empty store, uncalibrated, at the default offsets
        if not Path(stores_e[sd]).exists():
            ProfileStore(stores[sd]).copy_to(stores_e[sd])
    rounds: list[list[TrialSpec]] = []  # rounds[j]: the j-th trial of every participant's sequence
    order: list[str] = []  # trial ids participant by participant (the records' order)
    for sd in seeds:
        for p in people[sd]:
            j = 0
            for mod in p.order:
                modes = ("paper", "elevation") if p.group == 2 and mod == "pointing" else ("paper",)
                for k in range(prof.trials):
                    while len(rounds) <= j:
                        rounds.append([])
                    for mode in modes:
                        rounds[j].append(TrialSpec(
                            "shoe.study", mod, int(substream(p.seed, f"{mod}{k}").integers(2**31)),
                            {"participant": p.to_dict(), "bank": banks[sd][p.pid]["bank"],
                             "store": stores_e[sd] if mode == "elevation" else stores[sd],
                             "trial": k, "shoes": shoes, "robot": prof.robot, "calibration": mode,
                             "study_seed": sd, **_shoe_param(prof)}))
                        order.append(rounds[j][-1].trial_id)
                    j += 1
    # A participant's trials run in their order, one round at a time: a group-2 trial loads the profile
    # that the participant's earlier trials saved (adjustments carry over, as in the study), so running two
    # of one participant's trials at once made a record depend on which finished first. Rounds are
    # parallel over participants; the stream is shared, so a killed run resumes where it stopped.
    done: dict[str, dict[str, Any]] = {}
    with keep_pools():  # one set of workers (and their robots) for all rounds
        for j, round_specs in enumerate(rounds):
            for r in run_trials(_trial, round_specs, stream_path=out / "trials.jsonl", n_workers=n_workers,
                                desc=f"shoe: trials {j + 1}/{len(rounds)}", progress=progress):
                done[r["trial_id"]] = r
    recs = [done[t] for t in order]
    by_seed: dict[int, list[dict[str, Any]]] = {sd: [] for sd in seeds}
    for r in recs:
        by_seed[int(r["params"]["study_seed"])].append(r)
    return {sd: (by_seed[sd], people[sd], banks[sd]) for sd in seeds}


def run_study(out_dir: Path, profile: str = "quick", seed: int = 2019, progress: bool = True,
              n_workers: int | None = None, robot: str | None = None, shoe: str | None = None) -> dict[str, Any]:
    """Run the study and write ``trials.jsonl``, ``trials.csv``, ``summary.json``, plots and ``comparison.md``.

    Args:
        robot: ``"sim"`` or ``"kinematic"`` (``"mujoco"``: ``"sim"``; None: the profile's, ``"sim"``).
        shoe: ``"geometric"`` or ``"mujoco"`` (:attr:`StudyProfile.shoe`; None: the profile's).

    Returns:
        the summary (the ``dressbot shoe study --json`` object).
    """
    prof = _profile(profile, robot, shoe)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # one rendered Kinect 1 frame per run: a worker forked from a process that rendered cannot render
    # (EGL), and world.reset() puts the shoes back where that frame saw them before every trial
    shoes, shoe_source = _locate_shoes(prof)
    recs, participants, banks = _run_seeds(out, prof, [seed], shoes, n_workers, progress)[seed]
    flat = [{k: v for k, v in r.items() if k not in ("params", "events")} for r in recs]
    write_table(flat, out / "trials.csv")
    summary = _finite(summarize(recs, participants, banks))
    summary["profile"] = profile
    summary["seed"] = seed
    summary["robot"] = prof.robot
    summary["shoe"] = prof.shoe
    summary["shoe_positions"] = {"source": shoe_source, "robot_frame_m": shoes}
    write_json(out / "summary.json", summary)
    try:
        plot_study(recs, out)
    except Exception as exc:  # plots are a convenience; never lose the numbers for them
        log.warning("shoe study plots failed: %s", exc)
    (out / "comparison.md").write_text(comparison_markdown(summary), encoding="utf-8")
    return summary


#: first held-out study seed (convention: study seeds 1000+ are held out)
HELD_OUT_STUDY_SEED = 1000


def effect_values(s: dict[str, Any]) -> dict[str, float | None]:
    """The effects of one study summary that :func:`run_studies` reports as distributions."""
    an = s.get("anova", {})

    def anova(dv: str, factor: str, key: str, which: str = "anova") -> float | None:
        a = s.get(which, {}).get(dv, {}) if which != "anova" else an.get(dv, {})
        r = a.get(factor) if isinstance(a, dict) else None
        return r.get(key) if isinstance(r, dict) else None

    g = s.get("groups", {})
    out: dict[str, float | None] = {
        "success_rate": s.get("success_rate"),
        "corrections_reduction": s.get("corrections_reduction"),
        "corrections_reduction_elevation": s.get("corrections_reduction_elevation"),
        "pointing_time_reduction": s.get("pointing_time_reduction"),
        "pointing_time_reduction_elevation": s.get("pointing_time_reduction_elevation"),
        "group1_pointing_slower": s.get("group1_pointing_slower"),
        "false_accepts_per_trial": s.get("false_accepts_per_trial"),
    }
    # the speech side and the shoe's fit, per trial of cells 1 and 2 (issue 16 brief: false accepts *and*
    # the confirmations they triggered; None where the study's session asks no confirmation)
    n = s.get("trials") or 0
    utt = s.get("utterances", {})
    conf = s.get("false_accept_confirmations")
    out["false_accept_confirmations_per_trial"] = conf / n if n and conf is not None else None
    for key in ("wrong_command_accepts", "reprompts"):
        out[f"{key}_per_trial"] = utt[key] / n if n and key in utt else None
    fits = s.get("fit_outcomes", {})
    out["shoes_dropped_per_trial"] = fits["dropped"] / n if n and "dropped" in fits else None
    for cell in ("1", "2", "2e"):
        for mod in ("speech", "pointing"):
            v = g.get(cell, {}).get(mod, {})
            out[f"corrections_{cell}_{mod}"] = v.get("corrections")
            out[f"time_completed_s_{cell}_{mod}"] = v.get("time_s")
            out[f"success_{cell}_{mod}"] = v.get("success_rate")
    for dv in ("corrections", "time_s"):
        for factor in ("group", "modality", "interaction"):
            out[f"anova_{dv}_{factor}_F"] = anova(dv, factor, "F")
            out[f"anova_{dv}_{factor}_p"] = anova(dv, factor, "p")
            out[f"anova_elevation_{dv}_{factor}_F"] = anova(dv, factor, "F", "anova_elevation")
            out[f"anova_elevation_{dv}_{factor}_p"] = anova(dv, factor, "p", "anova_elevation")
    return out


def run_studies(out_dir: Path, n_studies: int, profile: str = "quick", seed: int = 2019,
                held_out: int | None = None, progress: bool = True, n_workers: int | None = None,
                robot: str | None = None, shoe: str | None = None) -> dict[str, Any]:
    """Issue 16 item 6: the study as a distribution over study seeds (each a new set of participants).

    Development study seeds ``seed .. seed + n_studies - 1``; held-out study seeds ``1000 ..`` (``held_out``
    of them, default ``n_studies``), reported apart. All studies' jobs run in one parallel run over the
    trial backend. Writes ``studies.jsonl`` (one summary per study), ``distribution.json`` and
    ``distribution.md``.
    """
    if n_studies < 1:
        from dressbot.core.errors import InputError

        raise InputError(f"--studies: expected >= 1, got {n_studies}")
    prof = _profile(profile, robot, shoe)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dev = [seed + i for i in range(n_studies)]
    n_held = n_studies if held_out is None else held_out
    held = [HELD_OUT_STUDY_SEED + i for i in range(n_held) if HELD_OUT_STUDY_SEED + i not in dev]
    shoes, shoe_source = _locate_shoes(prof)
    per: dict[int, dict[str, Any]] = {}
    done_path = out / "studies.jsonl"
    if done_path.exists():  # resume: studies summarised by an earlier, interrupted run of this command
        for line in done_path.read_text(encoding="utf-8").splitlines():
            rec = json.loads(line)
            if int(rec["seed"]) in dev + held:
                per[int(rec["seed"])] = rec
    # dev and held-out seeds interleaved, so an interrupted run has some of each
    order = sorted(dev + held, key=lambda sd: ((dev.index(sd) + 0.5) / len(dev)) if sd in dev
                   else ((held.index(sd) + 0.5) / len(held)))
    todo = [sd for sd in order if sd not in per]
    # a few studies at a time (each batch parallel over the trial backend): an interrupted run keeps the
    # studies already finished, and the distribution is written after every batch
    for i in range(0, len(todo), STUDIES_PER_BATCH):
        batch = todo[i:i + STUDIES_PER_BATCH]
        runs = _run_seeds(out, prof, batch, shoes, n_workers, progress)
        with done_path.open("a", encoding="utf-8") as fh:
            for sd, (recs, people, banks) in runs.items():
                summ = _finite(summarize(recs, people, banks))
                short = {k: v for k, v in summ.items() if k not in ("participants", "personalisation")}
                per[sd] = {"seed": sd, "held_out": sd in held, **short}
                fh.write(json.dumps(per[sd], default=float) + "\n")
        _write_distribution(out, profile, prof, dev, held, per, shoe_source)
    return _write_distribution(out, profile, prof, dev, held, per, shoe_source)


#: study seeds run together by :func:`run_studies`
STUDIES_PER_BATCH = 2


def _write_distribution(out: Path, profile: str, prof: StudyProfile, dev: list[int], held: list[int],
                        per: dict[int, dict[str, Any]], shoe_source: str) -> dict[str, Any]:
    res: dict[str, Any] = {"profile": profile, "robot": prof.robot, "dev_seeds": [sd for sd in dev if sd in per],
                           "held_out_seeds": [sd for sd in held if sd in per],
                           "seeds_asked": {"dev": dev, "held_out": held},
                           "shoe_positions": {"source": shoe_source}, "paper": PAPER}
    for name, sds in (("dev", dev), ("held_out", held)):
        res[name] = distributions([effect_values(per[sd]) for sd in sds if sd in per])
    write_json(out / "distribution.json", _finite(res))
    (out / "distribution.md").write_text(distribution_markdown(res), encoding="utf-8")
    return res


def distribution_markdown(res: dict[str, Any]) -> str:
    """Table: each effect's median [95 % interval] over the dev and the held-out study seeds, beside the paper."""

    def cell(d: dict[str, Any] | None, pct: bool, p_value: bool = False) -> str:
        if not d or d.get("median") is None:
            return "n/a"
        return fmt(d, 100.0, 1, " %", show_n=True) if pct else fmt(d, 1.0, 4 if p_value else 2, show_n=True)

    rows = [
        ("task success", "success_rate", True, "97.5 %"),
        ("corrections reduced, group 2 (Algorithm 1) vs 1", "corrections_reduction", True, "79.2 %"),
        ("corrections reduced, group 2e (elevation ext.) vs 1", "corrections_reduction_elevation", True, "—"),
        ("pointing time reduced, group 2 vs 1", "pointing_time_reduction", True, "23.3 %"),
        ("pointing time reduced, group 2e vs 1", "pointing_time_reduction_elevation", True, "—"),
        ("group 1: pointing slower than speech", "group1_pointing_slower", True, "24.2 %"),
        ("ANOVA corrections, modality: F", "anova_corrections_modality_F", False, "5.022"),
        ("ANOVA corrections, modality: p", "anova_corrections_modality_p", False, "0.049"),
        ("ANOVA corrections, group: F", "anova_corrections_group_F", False, "10.011"),
        ("ANOVA corrections, group: p", "anova_corrections_group_p", False, "0.01"),
        ("ANOVA corrections, interaction: p", "anova_corrections_interaction_p", False, "—"),
        ("ANOVA time, group: F", "anova_time_s_group_F", False, "4.945"),
        ("ANOVA time, group: p", "anova_time_s_group_p", False, "0.05"),
        ("ANOVA time, modality: p", "anova_time_s_modality_p", False, "—"),
        ("ANOVA corrections, group (1 vs 2e): F", "anova_elevation_corrections_group_F", False, "—"),
        ("ANOVA corrections, group (1 vs 2e): p", "anova_elevation_corrections_group_p", False, "—"),
        ("false accepts per trial", "false_accepts_per_trial", False, "—"),
        ("confirmations after a false accept, per trial", "false_accept_confirmations_per_trial", False, "—"),
        ("commands taken for another command, per trial", "wrong_command_accepts_per_trial", False, "—"),
        ("experimenter re-prompts per trial", "reprompts_per_trial", False, "—"),
        ("shoes dropped per trial (of 2)", "shoes_dropped_per_trial", False, "0.025 (3 of 120 trials)"),
    ]
    for c in ("1", "2", "2e"):
        for mod in ("speech", "pointing"):
            rows.append((f"success, {c} {mod}", f"success_{c}_{mod}", True, "—"))
    for c in ("1", "2", "2e"):
        for mod in ("speech", "pointing"):
            rows.append((f"corrections per trial, {c} {mod}", f"corrections_{c}_{mod}", False, "(Fig. 9)"))
    for c in ("1", "2", "2e"):
        for mod in ("speech", "pointing"):
            rows.append((f"time of completed trials [s], {c} {mod}", f"time_completed_s_{c}_{mod}", False,
                         "(Fig. 10)"))
    lines = [
        "# Seed 002 study as a distribution over study seeds",
        "",
        f"Profile `{res['profile']}`, {res['robot']} WAM; dev study seeds {res['dev_seeds']}, held-out "
        f"{res['held_out_seeds']}. Median [2.5th, 97.5th percentile] over studies (each 12 new participants);"
        " the paper is one study.",
        "",
        "| effect | paper | dev seeds | held-out seeds |",
        "|---|---|---|---|",
    ]
    for label, key, pct, paper in rows:
        pv = key.endswith("_p")
        lines.append(f"| {label} | {paper} | {cell(res.get('dev', {}).get(key), pct, pv)} | "
                     f"{cell(res.get('held_out', {}).get(key), pct, pv)} |")
    return "\n".join(lines) + "\n"


def _finite(obj: Any) -> Any:
    """NaN/inf -> None, recursively (strict JSON; undefined ratios read "n/a")."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _mean(xs: Sequence[float]) -> float:
    return float(np.mean(xs)) if len(xs) else float("nan")


def summarize(recs: Sequence[dict[str, Any]], participants: Sequence[Participant],
              banks: dict[int, dict[str, Any]]) -> dict[str, Any]:
    """Success, per-cell means, reductions and the mixed ANOVAs.

    Cells: "1" (no personalisation), "2" (Algorithm 1 as written), "2e" (group 2's pointing trials with
    the labelled elevation extension; its speech trials are group 2's). Completion time is the mean over
    *completed* trials (both shoes on; issue 15 item 6), beside the mean over all trials. The paper's
    comparisons and ANOVAs use cells 1 and 2 (group 2's trials with Algorithm 1); the extension's
    ANOVA uses group 1 vs group 2 with 2e's pointing trials.
    """
    rows = [r["metrics"] | {"time_s": r["time_s"], "success": bool(r["success"])} for r in recs]
    for r in rows:
        r.setdefault("cell", str(r["group"]))
    paper_rows = [r for r in rows if r["cell"] != "2e"]
    ext_rows = [r for r in rows if r["cell"] == "1" or (r["cell"] == "2" and r["modality"] == "speech")
                or r["cell"] == "2e"]

    def cell_rows(cell: str, mod: str) -> list[dict[str, Any]]:
        src = [r for r in rows if r["cell"] == "2"] if cell == "2e" and mod == "speech" else rows
        want = "2" if cell == "2e" and mod == "speech" else cell
        return [r for r in src if r["cell"] == want and r["modality"] == mod]

    groups: dict[str, Any] = {}
    for cell in ("1", "2", "2e"):
        groups[cell] = {}
        for mod in ("speech", "pointing"):
            sel = cell_rows(cell, mod)
            done = [r for r in sel if r["success"]]
            groups[cell][mod] = {
                "corrections": _mean([r["corrections"] for r in sel]),
                "time_s": _mean([r["time_s"] for r in done]),
                "time_all_s": _mean([r["time_s"] for r in sel]),
                "completed": len(done),
                "success_rate": _mean([r["S_i"] for r in sel]),
                "rejected_utterances": _mean([r["rejected"] for r in sel]),
                "false_accepts": _mean([r.get("false_accepts", 0) for r in sel]),
                "trials": len(sel),
            }
    success = _mean([r["S_i"] for r in paper_rows])

    def red(a: float, b: float) -> float:
        return (a - b) / a if a and math.isfinite(a) and a > 0 else float("nan")

    g1, g2, g2e = groups["1"], groups["2"], groups["2e"]
    c1 = _mean([r["corrections"] for r in paper_rows if r["group"] == 1])
    c2 = _mean([r["corrections"] for r in paper_rows if r["group"] == 2])
    c2e = _mean([r["corrections"] for r in ext_rows if r["group"] == 2])
    fits = [o for r in paper_rows for o in r.get("fit_outcomes", [])]
    confirm = [r.get("false_accept_confirmations") for r in paper_rows]
    summary: dict[str, Any] = {
        "success_rate": success,
        "trials": len(paper_rows),
        "trials_elevation": sum(1 for r in rows if r["cell"] == "2e"),
        "groups": groups,
        "corrections_reduction": red(c1, c2),
        "corrections_reduction_pointing": red(g1["pointing"]["corrections"], g2["pointing"]["corrections"]),
        "corrections_reduction_elevation": red(c1, c2e),
        "pointing_time_reduction": red(g1["pointing"]["time_s"], g2["pointing"]["time_s"]),
        "pointing_time_reduction_elevation": red(g1["pointing"]["time_s"], g2e["pointing"]["time_s"]),
        "group1_pointing_slower": (g1["pointing"]["time_s"] - g1["speech"]["time_s"]) / g1["speech"]["time_s"]
        if g1["speech"]["time_s"] else float("nan"),
        "completed_trials": sum(1 for r in paper_rows if r["success"]),
        "fit_outcomes": {k: fits.count(k) for k in ("on", "dropped", "not_on")},
        "utterances": {k: int(sum(r.get(k, 0) for r in paper_rows))
                       for k in ("utterances", "near_misses", "out_of_grammar", "repetitions", "false_accepts",
                                 "wrong_command_accepts", "reprompts", "pointing_failed")},
        "false_accepts_per_trial": _mean([r.get("false_accepts", 0) for r in paper_rows]),
        "false_accept_confirmations": (int(sum(c for c in confirm if c is not None))
                                       if any(c is not None for c in confirm) else None),
        "recognition_accuracy": _mean([m["recognition_accuracy"] for m in banks.values()]),
        "recognition_accuracy_repeat": _mean([m["recognition_accuracy_repeat"] for m in banks.values()]),
        "distractor_accept_rate": _mean([m.get("distractor_accept_rate", float("nan")) for m in banks.values()]),
        "personalisation": {
            f"P{pid:02d}": {k: m[k] for k in ("A", "B_rad", "elev_A", "elev_B_rad", "d_xy_m", "d_z_m",
                                              "calibrated", "adjusted") if k in m}
            for pid, m in banks.items() if "A" in m
        },
        "participants": [p.to_dict() for p in participants],
    }
    summary["anova"] = mixed_anovas(paper_rows)
    summary["anova_elevation"] = mixed_anovas(ext_rows)
    return summary


def mixed_anovas(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mixed ANOVA (between: group, within: modality) on per-participant means of each metric."""
    try:
        import pandas as pd
        import pingouin as pg
    except ModuleNotFoundError:
        return {"error": "statistics need the optional extra: pip install 'dressbot[stats]'"}
    df = pd.DataFrame(rows)
    agg = df.groupby(["participant", "group", "modality"], as_index=False)[["corrections", "time_s", "S_i"]].mean()
    out: dict[str, Any] = {}
    if agg["participant"].nunique() < 4:
        return {"error": "too few participants for a mixed ANOVA"}
    for dv in ("corrections", "time_s", "S_i"):
        if float(agg[dv].std()) == 0.0:
            out[dv] = {"error": "no variance"}
            continue
        try:
            aov = pg.mixed_anova(data=agg, dv=dv, within="modality", between="group", subject="participant")
        except Exception as exc:
            out[dv] = {"error": str(exc)}
            continue
        res = {}
        for _, row in aov.iterrows():
            key = {"group": "group", "modality": "modality", "Interaction": "interaction"}.get(str(row["Source"]))
            if key is None:
                continue
            p_col = "p_unc" if "p_unc" in row.index else "p-unc"  # pingouin >= 0.7 renamed the column
            f = float(row["F"]) if row["F"] == row["F"] else None
            p = float(row[p_col]) if row[p_col] == row[p_col] else None
            res[key] = {"F": f, "df1": int(row["DF1"]), "df2": int(row["DF2"]), "p": p}
        out[dv] = res
    return out


def plot_study(recs: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """Figs. 9-10 analogues: corrections and completion time per modality and group (mean ± SD)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r["metrics"] | {"time_s": r["time_s"]} for r in recs
            if r["metrics"].get("cell") != "2e"]
    paths = []
    for key, ylabel, fname in (("corrections", "corrections per trial", "fig9_corrections.png"),
                               ("time_s", "task completion time [s]", "fig10_time.png")):
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        for i, g in enumerate((1, 2)):
            means, sds = [], []
            for mod in ("speech", "pointing"):
                v = [r[key] for r in rows if r["group"] == g and r["modality"] == mod]
                means.append(_mean(v))
                sds.append(float(np.std(v)) if v else 0.0)
            ax.bar(np.arange(2) + (i - 0.5) * 0.38, means, 0.36, yerr=sds, capsize=3, label=f"Group {g}")
        ax.set_xticks([0, 1], ["speech", "pointing"])
        ax.set_ylabel(ylabel)
        ax.legend(frameon=False)
        fig.tight_layout()
        p = out / fname
        fig.savefig(p, dpi=120)
        plt.close(fig)
        paths.append(p)
    return paths


def _fmt(x: float | None, spec: str) -> str:
    return format(x, spec) if x is not None and x == x else "n/a"


def _fmt_anova(a: dict[str, Any] | None) -> str:
    if not a or a.get("F") is None:
        return "n/a"
    return f"F({a['df1']}, {a['df2']}) = {a['F']:.3f}, p = {a['p']:.3f}"


def comparison_markdown(s: dict[str, Any]) -> str:
    """Markdown table of the study beside the paper's numbers."""
    an = s.get("anova", {})

    def pct(x: float | None) -> str:
        return f"{100 * x:.1f} %" if x is not None and x == x else "n/a"

    lines = [
        "# Seed 002 user study: paper vs. simulated participants",
        "",
        f"Profile `{s.get('profile')}`, seed {s.get('seed')}, {s['trials']} trials, "
        f"{ {'sim': 'MuJoCo', 'mujoco': 'MuJoCo'}.get(str(s.get('robot')), 'kinematic')} WAM. Simulated people, real "
        "recogniser on espeak-ng speech; NASA-TLX is not simulated (see `dressbot shoe tlx`).",
        "",
        "| quantity | paper | ours |",
        "|---|---|---|",
        f"| task success (all trials) | 97.5 % | {pct(s['success_rate'])} |",
        f"| corrections reduced by personalisation (group 2 vs 1) | 79.2 % | {pct(s['corrections_reduction'])} "
        f"(pointing only: {pct(s['corrections_reduction_pointing'])}) |",
        f"| pointing time reduced by personalisation | 23.3 % | {pct(s['pointing_time_reduction'])} |",
        f"| group 1: pointing slower than speech | 24.2 % | {pct(s['group1_pointing_slower'])} |",
        f"| ANOVA corrections, modality | F(1, 10) = 5.022, p = 0.049 | "
        f"{_fmt_anova(an.get('corrections', {}).get('modality'))} |",
        f"| ANOVA corrections, group | F(1, 10) = 10.011, p = 0.01 | "
        f"{_fmt_anova(an.get('corrections', {}).get('group'))} |",
        f"| ANOVA time, group | F(1, 10) = 4.945, p = 0.05 | {_fmt_anova(an.get('time_s', {}).get('group'))} |",
        "| *extension (not in the paper)*: corrections reduced, group 2e (elevation) vs 1 | — | "
        f"{pct(s.get('corrections_reduction_elevation'))} |",
        "| *extension*: pointing time reduced, group 2e vs 1 | — | "
        f"{pct(s.get('pointing_time_reduction_elevation'))} |",
        "| *extension*: ANOVA corrections, group (1 vs 2e) | — | "
        f"{_fmt_anova(s.get('anova_elevation', {}).get('corrections', {}).get('group'))} |",
        "",
        "| group | modality | corrections | time, completed trials [s] | completed | time, all [s] | success | "
        "rejected utterances | false accepts |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for g, mods in s["groups"].items():
        for mod, v in mods.items():
            lines.append(f"| {g} | {mod} | {_fmt(v['corrections'], '.2f')} | {_fmt(v['time_s'], '.1f')} | "
                         f"{v.get('completed', 'n/a')}/{v['trials']} | {_fmt(v.get('time_all_s'), '.1f')} | "
                         f"{pct(v['success_rate'])} | {_fmt(v['rejected_utterances'], '.2f')} | "
                         f"{_fmt(v.get('false_accepts'), '.2f')} |")
    lines.append("")
    lines.append("Group 2e = group 2's participants with the elevation extension (same calibration samples, same "
                 "trial seeds); its speech trials are group 2's.")
    u = s.get("utterances", {})
    fo = s.get("fit_outcomes", {})
    conf = s.get("false_accept_confirmations")
    lines.append(f"Utterances (cells 1 and 2): {u.get('utterances')} in all; {u.get('near_misses')} near-miss and "
                 f"{u.get('out_of_grammar')} out-of-grammar phrases, {u.get('repetitions')} repetitions; "
                 f"{u.get('false_accepts')} false accepts ("
                 f"{'confirmations not counted: the session asks none' if conf is None else f'{conf} confirmed'}"
                 f"), {u.get('wrong_command_accepts')} commands taken as another command, "
                 f"{u.get('reprompts')} experimenter re-prompts, {u.get('pointing_failed')} pointing rays that "
                 f"missed the shoe plane. Feet: {fo.get('on')} shoes on, {fo.get('dropped')} dropped (foot met the "
                 f"shoe off its opening), {fo.get('not_on')} through the opening but not on.")
    lines.append("")
    lines.append(f"Recogniser: {pct(s['recognition_accuracy'])} of the participants' first-attempt renditions "
                 f"(and {pct(s['recognition_accuracy_repeat'])} of their louder, slower repeats) were recognised as "
                 "the intended command; the rest were rejected (the robot asks again) or misrecognised.")
    return "\n".join(lines) + "\n"


def summary_json(s: dict[str, Any]) -> str:
    """The ``--json`` object: success_rate, groups, anova (plus the reductions)."""
    keep = {k: s[k] for k in ("success_rate", "groups", "anova", "corrections_reduction",
                              "corrections_reduction_pointing", "pointing_time_reduction", "group1_pointing_slower",
                              "recognition_accuracy", "trials", "anova_elevation", "corrections_reduction_elevation",
                              "pointing_time_reduction_elevation", "utterances", "fit_outcomes",
                              "false_accepts_per_trial", "false_accept_confirmations") if k in s}
    return json.dumps(keep, default=float)

"""``dressbot/ShoeFitting-v0``: seed 002's shoe-fitting assistant on the Barrett WAM as a Gymnasium
environment.

An episode is one trial of the simulated user study (``tasks.shoe.study``) for the trial seed: one
participant (by default the first group-1 participant of study seed 2019; their utterance bank built once
per spec) in one modality, the WAM at the assistant's home, the four shoes on the platform
(:func:`~dressbot.tasks.shoe.study.set_up_trial`). The participant asks for the blue shoe, then the green
one (:data:`~dressbot.tasks.shoe.study.REQUESTED_SHOES`); the observation's ``task/requested`` says which
(one-hot over the scene's shoe colours, all zero when both requests are over) and ``task/holding`` what the
gripper reports (1 if it holds something). The policy drives the WAM's 7 joints (or its tip) and the
gripper through two cues, elements of the action after the velocities: ``close_gripper`` (grasp at a
shoe's ribbon marker) and ``open_gripper`` (release). A release while the gripper holds a shoe is the
delivery of the current request: the participant, sitting with the right leg extended towards the robot,
pushes the foot into the hanging shoe (:meth:`~dressbot.tasks.shoe.participants.SimulatedUser.push_foot_in`,
the geometry of ``tasks.shoe.shoe_fit``), with a placement error that grows with the distance between the
gripper and the participant's preferred delivery point (eq. (7) at their preferred offsets); the request
is delivered if the released shoe (the oracle ``carried_shoe``) is the requested one and the foot ends
inside it. Success is the trial's criterion: both shoes on the foot (S_i = 1, eq. (11)).

The task's own controller (:meth:`ShoeEpisode.controller`) is the trial's: the scripted participant talks
to the assistant's state machine (:func:`~dressbot.tasks.shoe.study.run_controller`), whose motions run on
the env's robot through the lock-step proxy; the env then reads the trial's own count of deliveries.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.experiments.runner import TrialResult, TrialSpec
from dressbot.sim.interfaces import CameraInterface, GraspStatus, Robot
from dressbot.tasks.shoe.backends import ROBOTS, SimShoeBackend, make_backend, robot_choice
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.motion import delivery_position
from dressbot.tasks.shoe.participants import Participant, make_participants
from dressbot.tasks.shoe.personalization import DeliveryOffset
from dressbot.tasks.shoe.study import (
    REQUESTED_SHOES,
    SIM_CONTROL_PERIOD_S,
    SIM_TIMESTEP_S,
    ShoeRun,
    ShoeTrial,
    evaluate_trial,
    run_controller,
    set_up_trial,
)

F64 = NDArray[np.float64]
#: the gripper cues, in action order
CUES = ("close_gripper", "open_gripper")
MODALITIES = ("speech", "pointing")
#: the study seed whose participants the env uses by default (the study's default seed)
DEFAULT_STUDY_SEED = 2019


class ShoeEpisode:
    """One shoe-fitting trial, driven by the env (:class:`~dressbot.envs.base.EnvTask`)."""

    arm_names: tuple[str, ...] = ("arm",)

    def __init__(self, spec: ShoeEnvSpec, seed: int) -> None:
        self.spec = spec
        # a new WAM backend per episode (as a new study worker's first trial): the robot's noise streams
        # (joint tracking, wrench estimate) start from their seeds, so reset(seed) is deterministic
        self.backend = make_backend(spec.robot, spec.config, timestep_s=SIM_TIMESTEP_S,
                                    control_period_s=SIM_CONTROL_PERIOD_S)
        try:
            self.trial: ShoeTrial = set_up_trial(spec.trial_spec(seed), backend=self.backend)
        except BaseException:
            self.backend.close()
            raise
        self.robot: Robot = self.backend.robot
        #: Kinect 1 over the platform (the MuJoCo scene's camera the shoes are located with)
        self.camera: CameraInterface | None = (self.backend.scene.world.camera("kinect1")
                                               if isinstance(self.backend, SimShoeBackend) else None)
        #: the controller's progress (its deliveries, the shoe it serves now)
        self.run = ShoeRun()
        self.controlled = False
        #: the policy's deliveries: (requested, released shoe or None, foot in the shoe)
        self.deliveries: list[tuple[str, str | None, bool]] = []
        #: the controller's trial result (as the study's trial returns it) once it has ended
        self.result: TrialResult | None = None
        u = self.trial.user
        cfg = spec.config
        q_ext = u.body.extend_leg(u.q_rest, "right", 1.0)
        jp = u.body.joint_positions(q_ext)
        to_robot = np.array([0.0, 0.0, cfg.scene.robot_base_z_m])
        #: evaluation only (the participant's body): where this participant wants the shoe, robot frame [m]
        self._preferred_m = delivery_position(jp["right_ankle"] - to_robot, jp["right_knee"] - to_robot,
                                              DeliveryOffset(u.p.preferred_dxy_m, u.p.preferred_dz_m))
        self._foot = u.body.foot_capsule("right", q_ext)
        self._markers = {c: np.asarray(p, dtype=float) for c, p in cfg.scene.shoe_positions().items()}

    # ------------------------------------------------------------------ the task state
    def requested(self) -> str | None:
        """The shoe the participant asks for now (None: both requests are over)."""
        if self.controlled:
            return self.run.requested
        n = len(self.deliveries)
        return REQUESTED_SHOES[n] if n < len(REQUESTED_SHOES) else None

    def task_observation(self) -> dict[str, F64]:
        req = self.requested()
        onehot = np.array([1.0 if c == req else 0.0 for c in self.spec.colors])
        holding = self.robot.arm("arm").grasp_status() is GraspStatus.HOLDING
        return {"task/requested": onehot, "task/holding": np.array([1.0 if holding else 0.0])}

    def delivered(self) -> int:
        """Shoes on the foot so far (the controller's count or the policy's deliveries)."""
        return self.run.delivered + sum(ok for _, _, ok in self.deliveries)

    def evaluate(self, with_error: bool) -> tuple[bool, float, str]:
        """Success: both requested shoes on the foot. Error [m]: the gripper's way still to go — to the
        requested shoe's marker unless it is carried, from there to the participant's preferred delivery
        point, and the same for a request still to come. The episode ends when both requests are over
        (the controller's trial has ended, or both shoes were released)."""
        ok = self.delivered() == len(REQUESTED_SHOES)
        err = float("nan")
        if with_error:
            req = self.requested()
            tip = self.trial.motion.tip_position()
            err = 0.0
            if req is not None:
                carried = self.backend.carried_shoe()
                if carried == req:
                    err += float(np.linalg.norm(tip - self._preferred_m))
                else:
                    err += float(np.linalg.norm(tip - self._markers[req])
                                 + np.linalg.norm(self._markers[req] - self._preferred_m))
                later = REQUESTED_SHOES[REQUESTED_SHOES.index(req) + 1:]
                err += sum(2.0 * float(np.linalg.norm(self._markers[c] - self._preferred_m)) for c in later)
        over = self.run.finished if self.controlled else self.requested() is None
        ending = "" if ok or not over else ("safety_stop" if self.run.safety_stop else "trial_over")
        return ok, err, ending

    def cue(self, name: str) -> None:
        """``close_gripper`` / ``open_gripper`` on the WAM; a release of a held shoe is a delivery (module
        docstring)."""
        arm = self.robot.arm("arm")
        if name == "close_gripper":
            arm.close_gripper()
        elif name == "open_gripper":
            held = arm.grasp_status() is GraspStatus.HOLDING
            body = self.backend.carried_shoe()  # the oracle: which shoe really hangs at the foot
            arm.open_gripper()
            req = self.requested()
            if held and req is not None:
                mismatch = float(np.linalg.norm(self.trial.motion.tip_position() - self._preferred_m))
                on = self.trial.user.push_foot_in(mismatch, self._foot)
                self.deliveries.append((req, body, bool(on and body == req)))
        else:
            raise InputError(f"cue: {name!r} is not one of {', '.join(CUES)}")

    def controller(self, robot: Robot) -> TrialResult:
        """The study's trial over ``robot``: the assistant's motions run on the proxy, the participant's
        script and the session as in :func:`~dressbot.tasks.shoe.study.run_controller`."""
        motion = self.trial.motion
        own_robot, own_arm = motion.robot, motion.arm
        self.controlled = True
        motion.robot, motion.arm = robot, robot.arm(motion.arm_name)
        try:
            run_controller(self.trial, self.run)
        finally:
            motion.robot, motion.arm = own_robot, own_arm
        self.result = evaluate_trial(self.trial, self.run)
        return self.result

    def close(self) -> None:
        self.backend.close()


@dataclass
class ShoeEnvSpec:
    """The shoe task for :class:`~dressbot.envs.base.DressingEnv`.

    Args:
        robot: ``"kinematic"`` (the kinematic WAM, rigid shoes) or ``"sim"`` (the MuJoCo WAM scene).
        modality: ``"speech"`` or ``"pointing"`` (how the scripted participant selects a shoe when the
            paper's controller runs).
        participant: the participant (default: the first group-1 participant of study seed 2019).
        bank: their utterance bank (``participants.build_bank``; default: built once, 1 rendition).
        store: the profile store (SQLite path) of a group-2 participant (their personalisation).
    """

    robot: str = "kinematic"
    modality: str = "speech"
    participant: Participant | None = None
    bank: dict[str, Any] | None = None
    store: str | None = None
    config: AssistConfig = field(default_factory=lambda: AssistConfig(confirm_motion=False))
    robot_name: str = "wam"
    arm_names: tuple[str, ...] = ShoeEpisode.arm_names
    cues: tuple[str, ...] = CUES

    def __post_init__(self) -> None:
        self.robot = robot_choice(self.robot)
        if self.modality not in MODALITIES:
            raise InputError(f"modality: {self.modality!r} is not one of {', '.join(MODALITIES)}")
        if self.participant is None:
            self.participant = next(p for p in make_participants(DEFAULT_STUDY_SEED) if p.group == 1)
        if self.participant.group == 2 and self.store is None:
            raise InputError("store: a group-2 participant needs their profile store (the study's profiles.sqlite3)")

    @property
    def colors(self) -> tuple[str, ...]:
        return tuple(self.config.scene.colors)

    @property
    def task_observation_space(self) -> dict[str, spaces.Box]:
        return {"task/requested": spaces.Box(0.0, 1.0, (len(self.colors),), np.float64),
                "task/holding": spaces.Box(0.0, 1.0, (1,), np.float64)}

    @property
    def control_period_s(self) -> float:
        return SIM_CONTROL_PERIOD_S

    @property
    def image_size(self) -> tuple[int, int] | None:
        """Kinect 1's image (the MuJoCo scene only)."""
        if self.robot != "sim":
            return None
        from dressbot.tasks.shoe.scene import kinect1_config

        cam = kinect1_config(self.config.scene)
        return cam.height, cam.width

    def utterance_bank(self) -> dict[str, Any]:
        if self.bank is None:
            from dressbot.hri.speech import shared_recognizer
            from dressbot.tasks.shoe.participants import PERSONALIZATION_UTTERANCES, TASK_UTTERANCES, build_bank

            assert self.participant is not None
            utts = TASK_UTTERANCES + (PERSONALIZATION_UTTERANCES if self.participant.group == 2 else ())
            self.bank = build_bank(self.participant, utts, 1, shared_recognizer())
        return self.bank

    def trial_spec(self, seed: int) -> TrialSpec:
        """The study's trial spec for trial seed ``seed``."""
        assert self.participant is not None
        return TrialSpec("shoe.study", self.modality, int(seed),
                         {"participant": self.participant.to_dict(), "bank": self.utterance_bank(),
                          "store": self.store, "shoes": None, "robot": self.robot, "calibration": "paper"})

    def build(self, seed: int) -> ShoeEpisode:
        return ShoeEpisode(self, seed)


def make_shoe_spec(robot: str = "kinematic", modality: str = "speech", participant: Participant | None = None,
                   bank: dict[str, Any] | None = None, store: str | None = None) -> ShoeEnvSpec:
    """The spec from keyword arguments (``gymnasium.make("dressbot/ShoeFitting-v0", robot="sim")``)."""
    return ShoeEnvSpec(robot=robot, modality=modality, participant=participant, bank=bank, store=store)


__all__ = ["CUES", "ROBOTS", "ShoeEnvSpec", "ShoeEpisode", "make_shoe_spec"]

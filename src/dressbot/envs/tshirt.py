"""``dressbot/TShirtDressing-v0``: seed 001's bi-manual T-shirt dressing of a mannequin as a Gymnasium env.

An episode is one testing-phase trial (the same initial condition as ``dressbot tshirt run --seed S`` at the
spec's inclination): Baxter holds the T-shirt by both armholes at the teacher's home poses, the mannequin's
arms are at the scenario's inclination (plus the trial's posture jitter), set up by
:func:`dressbot.tasks.tshirt.execution.set_up_trial`. Actions drive both of Baxter's arms; the episode
succeeds by the trial's own criterion (:func:`~dressbot.tasks.tshirt.execution.armhole_outcomes`: both
armholes on the arm and past ``success_fraction`` of the upper arm), read from the garment's state for
evaluation only. The task's own controller (:func:`~dressbot.tasks.tshirt.execution.run_controller`) is
seed 001's: Kinect perception and calibration, the generalised DMP plan, and the force-threshold failure
detector that stops and backs off.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from dressbot.core.errors import InputError
from dressbot.sim.interfaces import CameraInterface, Robot
from dressbot.tasks.tshirt.execution import (
    ControllerRun,
    armhole_outcomes,
    required_depth_m,
    run_controller,
    set_up_trial,
)
from dressbot.tasks.tshirt.mannequin import ARMS
from dressbot.tasks.tshirt.scene import BACKENDS
from dressbot.tasks.tshirt.system import LearnedSkill, TShirtScenario

#: the failure detector's threshold of the env's controller [N] (docs/tshirt.md's example; in the range
#: of the thresholds the detector evaluation learns)
DEFAULT_DETECTOR_N = 20.0
#: armhole states from which the garment cannot be dressed any more (the episode ends)
TERMINAL_STATES = ("missed", "dropped")


class TShirtEpisode:
    """One T-shirt trial's scene, driven by the env (:class:`~dressbot.envs.base.EnvTask`)."""

    arm_names: tuple[str, ...] = ARMS

    def __init__(self, scenario: TShirtScenario, seed: int, skill: LearnedSkill | None, backend: str) -> None:
        self.trial = set_up_trial(scenario, seed, skill, backend)
        self.robot: Robot = self.trial.setup.robot
        self.camera: CameraInterface | None = self.trial.setup.camera
        self.run: ControllerRun | None = None

    def evaluate(self, with_error: bool) -> tuple[bool, float, str]:
        """Success by the trial's criterion; the error is the depth still missing on both arms [m] (an
        armhole not on its arm misses the whole required depth); the episode ends when an armhole has
        missed the arm or dropped from its gripper."""
        outcome, depth_m = armhole_outcomes(self.trial)
        ok = all(o == "success" for o in outcome.values())
        err = 0.0
        for arm in ARMS:
            need = required_depth_m(self.trial, arm)
            err += max(0.0, need - depth_m[arm]) if self.trial.garment.armholes[arm].state.state == "on_arm" else need
        ending = next((f"{arm}_{outcome[arm]}" for arm in ARMS if outcome[arm] in TERMINAL_STATES), "")
        return ok, err, "" if ok else ending

    def controller(self, robot: Robot) -> ControllerRun:
        """Seed 001's testing phase, as ``tasks.tshirt.execution.run_trial`` runs it, over ``robot``."""
        self.run = run_controller(self.trial, robot)
        return self.run

    def close(self) -> None:
        self.robot.close()


@dataclass
class TShirtEnvSpec:
    """The T-shirt task for :class:`~dressbot.envs.base.DressingEnv`.

    Args:
        scenario: the trial scenario (inclination, detector threshold, garment, sensor, ...).
        backend: ``"sim"`` (MuJoCo Baxter) or ``"kinematic"``.
        skill: the learned skill of the controller (default: learned from the scenario's teaching run on
            the same backend, as the CLI does).
    """

    scenario: TShirtScenario = field(
        default_factory=lambda: TShirtScenario(detector_threshold_n=DEFAULT_DETECTOR_N))
    backend: str = "sim"
    skill: LearnedSkill | None = None
    robot_name: str = "baxter"
    arm_names: tuple[str, ...] = ARMS

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise InputError(f"robot: {self.backend!r} is not one of {', '.join(BACKENDS)}")
        self.scenario.validate()

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.scenario.rate_hz

    @property
    def image_size(self) -> tuple[int, int] | None:
        """The Kinect v2-like camera's depth/colour image size (always in the scene)."""
        return self.scenario.kinect.height, self.scenario.kinect.width

    def build(self, seed: int) -> TShirtEpisode:
        return TShirtEpisode(self.scenario, seed, self.skill, self.backend)


def make_tshirt_spec(inclination_deg: float | None = None, detect_n: float | None = DEFAULT_DETECTOR_N,
                     robot: str = "sim", scenario: TShirtScenario | None = None,
                     skill: LearnedSkill | None = None) -> TShirtEnvSpec:
    """The spec from keyword arguments (``gymnasium.make("dressbot/TShirtDressing-v0", inclination_deg=-20,
    robot="kinematic")``). Without ``scenario``: the default scenario with the detector at ``detect_n`` [N]
    (None: no detector, as ``tshirt run`` without ``--detect``); with it, the scenario's own threshold.
    ``inclination_deg`` [deg] overrides the scenario's."""
    sc = scenario if scenario is not None else TShirtScenario(detector_threshold_n=detect_n)
    if inclination_deg is not None:
        sc = replace(sc, inclination_deg=float(inclination_deg))
    return TShirtEnvSpec(scenario=sc, backend=robot, skill=skill)


__all__ = ["DEFAULT_DETECTOR_N", "TShirtEnvSpec", "TShirtEpisode", "make_tshirt_spec"]

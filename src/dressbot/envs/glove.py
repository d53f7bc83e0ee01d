"""``dressbot/GloveDressing-v0``: seed 000's bi-manual glove dressing as a Gymnasium environment.

An episode is one Table I trial (the same initial condition as ``dressbot glove run --seed S``): Baxter
holds nothing, the glove lies on the hand, both arms start at their park poses. Actions drive Baxter's two
arms; the episode succeeds by the trial's own criterion (``tasks.glove.scoring.success``: every glove
finger on its own finger and every skeleton point within the success tolerance of its target), read
through the trial's evaluation oracle. The task's own controller is seed 000's Algorithm 1 with its
primitives (``method="ours"``) or either baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from dressbot.core.errors import InputError, PerceptionError, SafetyStop
from dressbot.sim.interfaces import CameraInterface, Robot
from dressbot.tasks.glove.backend import ARMS, BAXTER_ARM
from dressbot.tasks.glove.config import GloveTaskConfig
from dressbot.tasks.glove.hand import make_hand
from dressbot.tasks.glove.scoring import success
from dressbot.tasks.glove.trial import METHODS, make_scenario, run_baseline_1, run_baseline_2, run_ours
from dressbot.tasks.glove.world import GloveWorld

PROGRAMS = {"ours": run_ours, "baseline_1": run_baseline_1, "baseline_2": run_baseline_2}


class GloveEpisode:
    """One glove trial's world, driven by the env (:class:`~dressbot.envs.base.EnvTask`)."""

    arm_names = tuple(sorted(BAXTER_ARM.values()))  # Baxter's ("left", "right")

    def __init__(self, method: str, scenario: str, config: GloveTaskConfig, seed: int, camera: bool) -> None:
        hand = make_hand()
        self.method = method
        self.world = GloveWorld(hand, make_scenario({"scenario": scenario}, seed).model(hand), config, seed,
                                render=camera)
        self.robot: Robot = self.world.robot
        self.camera: CameraInterface | None = self.world.rig.camera

    def evaluate(self, with_error: bool) -> tuple[bool, float, str]:
        """Success by ``tasks.glove.scoring.success``; the error is the sum of the skeleton points'
        distances from their targets [m]. Without ``with_error``, a glove whose fingers are not all on their
        own fingers is not a success and the distances are not computed (they cost more than a step)."""
        model = self.world.oracle.for_evaluation
        if not with_error and any(c != (i,) for i, c in enumerate(model.state.contains)):
            return False, float("nan"), ""
        ok, errors_m = success(model, self.world.cfg.success_tol_m)
        return ok, float(sum(errors_m.values())), ""

    def controller(self, robot: Robot) -> Any:
        """The method's program, as ``tasks.glove.trial.run_trial`` runs it, over ``robot``."""
        w = self.world
        w.robot = robot
        w.arms = {a: robot.arm(BAXTER_ARM[a]) for a in ARMS}
        try:
            return PROGRAMS[self.method](w)
        except (SafetyStop, PerceptionError) as exc:  # run_trial's endings of a trial
            return {"terminated": type(exc).__name__, "detail": str(exc)}

    def close(self) -> None:
        self.world.close()


@dataclass
class GloveEnvSpec:
    """The glove task for :class:`~dressbot.envs.base.DressingEnv`.

    Args:
        method: the task controller a :class:`~dressbot.envs.lockstep.ControllerPolicy` runs.
        scenario: ``"table1"`` (Table I's initial conditions) or ``"misplaced"``.
        config: the trial configuration (robot backend, perception, control gains).
        camera: give episodes the torso camera (needed for ``camera=True`` and rendering).
    """

    method: str = "ours"
    scenario: str = "table1"
    config: GloveTaskConfig = field(default_factory=GloveTaskConfig)
    camera: bool = False
    robot_name: str = "baxter"
    arm_names: tuple[str, ...] = GloveEpisode.arm_names

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"method: {self.method!r} is not one of {', '.join(METHODS)}")
        if self.scenario not in ("table1", "misplaced"):
            raise InputError(f"scenario: {self.scenario!r} is not one of 'table1', 'misplaced'")

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.config.control.rate_hz

    @property
    def image_size(self) -> tuple[int, int] | None:
        c = self.config
        if not (self.camera or c.perception == "image"):
            return None
        return int(c.image_height * c.render_scale), int(c.image_width * c.render_scale)

    def build(self, seed: int) -> GloveEpisode:
        return GloveEpisode(self.method, self.scenario, self.config, seed, camera=self.image_size is not None)


def make_glove_spec(method: str = "ours", scenario: str = "table1", robot: str | None = None,
                    perception: str | None = None, camera: bool = False,
                    config: GloveTaskConfig | None = None) -> GloveEnvSpec:
    """The spec from keyword arguments (``gymnasium.make("dressbot/GloveDressing-v0", robot="kinematic")``)."""
    cfg = config or GloveTaskConfig()
    if robot is not None:
        cfg = replace(cfg, robot_backend=robot)  # type: ignore[arg-type]
    if perception is not None:
        cfg = replace(cfg, perception=perception)  # type: ignore[arg-type]
    return GloveEnvSpec(method=method, scenario=scenario, config=cfg, camera=camera)


__all__ = ["GloveEnvSpec", "GloveEpisode", "make_glove_spec"]

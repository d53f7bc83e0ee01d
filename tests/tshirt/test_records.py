"""The T-shirt trial record at a safety stop: the reading that tripped the monitor is in it."""

from __future__ import annotations

from typing import Any

import numpy as np

from dressbot.core.errors import SafetyStop
from dressbot.tasks.tshirt.execution import evaluate_trial, run_controller, set_up_trial
from dressbot.tasks.tshirt.system import TShirtScenario

STOP_STEP = 350  # 0.5 s into the clothing part (it starts at step 300)
STOP_FORCE_N = 55.0


class _TrippingArm:
    """An arm whose estimate reads ``STOP_FORCE_N`` at the stop step and whose next command trips, as the
    safety monitor does on a contact force above its limit; otherwise the wrapped arm."""

    def __init__(self, arm: Any, robot: _TrippingRobot) -> None:
        self._arm, self._robot = arm, robot

    def __getattr__(self, name: str) -> Any:
        return getattr(self._arm, name)

    def estimated_wrench(self) -> np.ndarray:
        w = np.asarray(self._arm.estimated_wrench(), dtype=float).copy()
        if self._robot.steps == STOP_STEP:
            w[:3] = (STOP_FORCE_N, 0.0, 0.0)
        return w

    def command_joint_velocities(self, qd: Any) -> Any:
        if self._robot.steps == STOP_STEP:
            raise SafetyStop(f"safety stop of arm 'left' (force_limit): |F| = {STOP_FORCE_N} N > 40.0 N",
                             reason="force_limit")
        return self._arm.command_joint_velocities(qd)


class _TrippingRobot:
    """The trial's robot with its first arm ("left", commanded first) tripping at ``STOP_STEP``."""

    def __init__(self, robot: Any) -> None:
        self._robot, self.steps = robot, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._robot, name)

    def arm(self, name: str) -> Any:
        a = self._robot.arm(name)
        return _TrippingArm(a, self) if name == "left" else a

    def step(self) -> Any:
        self.steps += 1
        return self._robot.step()


def test_a_safety_stop_of_the_first_commanded_arm_keeps_its_reading_in_the_record() -> None:
    """Before, each arm was read and then commanded in turn, and the record kept complete periods only: a
    stop raised by the left arm's command dropped the left reading of that period (the one that tripped),
    so the recorded peak of a stopped trial could be a few newtons (seen: 5.9 N recorded, 60.3 N at the stop)."""
    trial = set_up_trial(TShirtScenario(), 100003, backend="kinematic")
    robot = _TrippingRobot(trial.setup.robot)
    try:
        run = run_controller(trial, robot)
    finally:
        trial.close()
    assert run.stopped is not None and "force_limit" in run.stopped
    out = evaluate_trial(trial, run)
    n_expected = STOP_STEP + 1 - int(round(run.clothing_start_s / trial.setup.robot.control_period_s))
    for arm in ("left", "right"):
        assert len(out.force_norm_n[arm]) == len(out.t_s) == n_expected
    assert out.force_norm_n["left"][-1] == STOP_FORCE_N
    assert float(np.max(out.force_norm_n["left"])) == STOP_FORCE_N

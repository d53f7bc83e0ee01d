"""The study's backends: one per worker process, reset before every trial."""

from __future__ import annotations

import numpy as np
import pytest

from dressbot.control.safety import SafetyStop
from dressbot.tasks.shoe.backends import make_backend
from dressbot.tasks.shoe.config import AssistConfig


@pytest.mark.parametrize("robot", ["kinematic", "sim"])
def test_reset_clears_the_last_trials_safety_stop(robot: str) -> None:
    backend = make_backend(robot, AssistConfig())
    try:
        arm = backend.robot.arm("arm")
        backend.robot.request_stop("user_stop", "test")
        with pytest.raises(SafetyStop):
            arm.command_joint_velocities(np.full(7, 0.05))
            backend.robot.step()
        assert backend.robot.safety.stopped("arm") is not None
        backend.reset()
        assert backend.robot.safety.stopped("arm") is None
        q0 = arm.q().copy()
        for _ in range(20):  # 0.2 s at 0.05 rad/s: 10 mrad commanded
            arm.command_joint_velocities(np.full(7, 0.05))
            backend.robot.step()
        # the next trial's arm moves (without the reset the first command raises); the MuJoCo arm's
        # velocity loop lags the command, so a quarter of the commanded travel is the bound
        assert float(np.max(np.abs(arm.q() - q0))) > 2.5e-3
    finally:
        backend.close()

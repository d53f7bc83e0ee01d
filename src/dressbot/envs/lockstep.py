"""A task's own controller as a Gymnasium policy: the controller runs against a lock-step robot proxy.

The papers' controllers are programs that command an arm and then wait one control period
(``robot.step()``), over and over. :class:`ControllerPolicy` turns such a program into a policy for a
:class:`~dressbot.envs.base.DressingEnv` without rewriting it:

* the program runs in a worker thread against :class:`LockstepRobot`, a robot-protocol proxy of the
  env's robot that forwards every read and every command (so the safety monitor, its exceptions and the
  task's reaction to them are exactly those of the task's own run), records the safe joint velocities
  each command returned, and, at ``step()``, hands control back to the env instead of advancing time;
* each call of the policy returns those recorded commands as the action; the env then applies the action
  through the same safety monitor (the filter has no memory, so the safe command passes unchanged) and
  advances the world by one control period; the next call lets the program continue.

The two threads strictly alternate (two semaphores), so a run is deterministic and replays the task's own
run step for step. When the program returns, the policy returns ``None``: the controller has finished.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import DressbotError
from dressbot.sim.interfaces import Arm, JointState, MoveResult, Pose, Robot
from dressbot.sim.motion import move_joints
from dressbot.sim.render import release_thread_context

F64 = NDArray[np.float64]
#: how long one side waits for the other before declaring the hand-off broken [s] (a stuck program)
HANDOFF_TIMEOUT_S = 600.0


class ControllerCancelled(BaseException):
    """Raised inside the controller thread when its policy is closed before the program ends (a
    ``BaseException``, so that task code catching ``Exception`` does not swallow it)."""


class _Handoff:
    """Strict alternation between the env's thread and the controller's thread."""

    def __init__(self) -> None:
        self.to_controller = threading.Semaphore(0)
        self.to_env = threading.Semaphore(0)
        self.cancelled = False

    def controller_waits(self) -> None:
        release_thread_context()  # a camera the controller rendered with can render in the env's thread
        self.to_env.release()
        if not self.to_controller.acquire(timeout=HANDOFF_TIMEOUT_S) or self.cancelled:
            raise ControllerCancelled()

    def env_waits(self) -> None:
        if not self.to_env.acquire(timeout=HANDOFF_TIMEOUT_S):
            raise DressbotError(f"the controller did not reach its next control period within {HANDOFF_TIMEOUT_S} s")


class LockstepArm:
    """An :class:`~dressbot.sim.interfaces.Arm` proxy that records the safe command of each period."""

    def __init__(self, arm: Arm, clock: Callable[[], float], timeout_s: float) -> None:
        self._arm = arm
        self._clock = clock
        self._timeout_s = timeout_s
        self.name = arm.name
        self.joint_names = arm.joint_names
        self.limits = arm.limits
        self._last = np.zeros(len(arm.joint_names))
        self._last_t = -np.inf

    def joint_state(self) -> JointState:
        return self._arm.joint_state()

    def q(self) -> F64:
        return self._arm.q()

    def qd(self) -> F64:
        return self._arm.qd()

    def tip_pose(self) -> Pose:
        return self._arm.tip_pose()

    def jacobian(self) -> F64:
        return self._arm.jacobian()

    def command_joint_velocities(self, qd_rad_s: ArrayLike) -> F64:
        safe = self._arm.command_joint_velocities(qd_rad_s)
        self._last = np.array(safe, dtype=float)
        self._last_t = self._clock()
        return safe

    def halt(self) -> None:
        self._arm.halt()
        self._last = np.zeros(len(self.joint_names))
        self._last_t = self._clock()

    def open_gripper(self) -> None:
        self._arm.open_gripper()

    def close_gripper(self) -> None:
        self._arm.close_gripper()

    def grasp_status(self) -> Any:
        return self._arm.grasp_status()

    def estimated_wrench(self) -> F64:
        return self._arm.estimated_wrench()

    def action(self) -> F64:
        """The command in force this period: the last one, unless the robot's command timeout has passed
        since it was sent (then the arm holds, as on the real robot)."""
        if self._clock() - self._last_t < self._timeout_s:
            return self._last.copy()
        return np.zeros(len(self.joint_names))


class LockstepRobot:
    """A :class:`~dressbot.sim.interfaces.Robot` proxy whose ``step()`` hands control to the env."""

    def __init__(self, robot: Robot, handoff: _Handoff) -> None:
        self._robot = robot
        self._handoff = handoff
        self.name = robot.name
        self.control_period_s = robot.control_period_s
        self.command_timeout_s = robot.command_timeout_s
        self._arms = {n: LockstepArm(a, robot.now, robot.command_timeout_s) for n, a in robot.arms.items()}

    @property
    def arms(self) -> Mapping[str, LockstepArm]:
        return self._arms

    def arm(self, name: str) -> LockstepArm:
        self._robot.arm(name)  # the robot's own error for an unknown name
        return self._arms[name]

    def base_pose(self) -> Pose:
        return self._robot.base_pose()

    def now(self) -> float:
        return self._robot.now()

    def step(self) -> None:
        self._handoff.controller_waits()

    def move_joints(self, targets_rad: Mapping[str, ArrayLike], duration_s: float | None = None,
                    should_stop: Callable[[], bool] | None = None) -> MoveResult:
        return move_joints(self, targets_rad, duration_s, should_stop)

    def request_stop(self, reason: str = "user_stop", detail: str = "") -> None:
        self._robot.request_stop(reason, detail)

    @property
    def sim(self) -> Any:
        return self._robot.sim

    def close(self) -> None:
        """The env owns the robot: closing it is the env's business."""

    def actions(self) -> dict[str, F64]:
        return {n: a.action() for n, a in self._arms.items()}


class ControllerPolicy:
    """The task's own controller as a policy of ``env`` (a :class:`~dressbot.envs.base.DressingEnv` after
    ``reset``): ``policy(observation)`` returns the next action, or None once the controller has finished.

    Args:
        env: the environment, already reset; the policy is valid for this episode only.
        program: ``program(robot) -> Any``, the controller to run against ``robot``; default: the task's
            own (``env.unwrapped.task.controller``).
    """

    def __init__(self, env: Any, program: Callable[[Robot], Any] | None = None) -> None:
        base = env.unwrapped
        self._env = base
        self._handoff = _Handoff()
        self.robot = LockstepRobot(base.robot, self._handoff)
        self._program = program if program is not None else base.task.controller
        self.finished = False
        self.result: Any = None
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None

    def _run(self) -> None:
        try:
            self.result = self._program(self.robot)
        except ControllerCancelled:
            return
        except BaseException as exc:  # re-raised in the env's thread
            self._error = exc
        finally:
            release_thread_context()
        self.finished = True
        self._handoff.to_env.release()

    def __call__(self, observation: Any = None) -> F64 | None:
        if self.finished:
            return None
        release_thread_context()  # the env's camera image leaves its context free for the controller
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="dressbot-controller-policy", daemon=True)
            self._thread.start()
        else:
            self._handoff.to_controller.release()
        self._handoff.env_waits()
        if self._error is not None:
            raise self._error
        if self.finished:
            return None
        return self._env.action_from_commands(self.robot.actions())

    def close(self) -> None:
        """Stop the controller thread if it is still waiting for a control period."""
        if self._thread is not None and self._thread.is_alive():
            self._handoff.cancelled = True
            self._handoff.to_controller.release()
            self._thread.join(timeout=10.0)


__all__ = ["ControllerCancelled", "ControllerPolicy", "LockstepArm", "LockstepRobot"]

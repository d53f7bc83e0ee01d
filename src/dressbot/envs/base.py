"""One Gymnasium environment for every dressing task, over the robot protocol.

:class:`DressingEnv` is the whole env; a task contributes only an :class:`EnvTask` (what one episode
is: its world and robot, its success criterion, its own controller) built by a factory from the episode's
seed. The env knows nothing about garments or people:

* **actions** are joint velocities [rad/s] of the task's arms, concatenated in :attr:`EnvTask.arm_names`
  order (``action_type="joint_velocity"``), or grasp-point twists [m/s; rad/s] of those arms in the world
  frame, mapped to joint velocities with seed 000 eq. (3) (``"tip_velocity"``); either way every command
  goes through the robot's one safety monitor, and a trip of the monitor ends the episode; a task whose
  person acts when told (the jacket's user reaching into an armhole) adds one element in [0, 1] per cue
  (:attr:`TaskSpec` ``cues``) after the arms' velocities: a value above 0.5 gives that cue before the step;
* **observations** are what the robot senses: per arm ``<arm>/q`` [rad], ``<arm>/qd`` [rad/s],
  ``<arm>/tip_pose`` (position [m] and quaternion w, x, y, z, world frame), ``<arm>/wrench`` (the robot's
  own wrench estimate on the end effector [N, N m], world frame — the signal the papers' controllers use,
  not the true force), ``time`` [s] since the start of the episode, and with ``camera=True`` the task
  camera's RGB image; a task may add its own fields (``task/...``: e.g. the shoe the participant asks
  for), declared by its spec's ``task_observation_space`` and read by its episode's
  ``task_observation()``;
* **rewards** come from the task's success criterion: ``+1`` when an episode ends in success, plus (with
  ``reward="dense"``) the decrease of the task's error [m] since the last step (potential-based shaping,
  so it does not change which policies are optimal);
* **termination**: success, or a safety stop, or the task's own end (a task whose scene can no longer
  change, e.g. the garment was dropped); **truncation** at ``max_episode_s`` of simulated time.

The success criterion and the error are read through the task's evaluation oracle (the same one a trial
is scored with); they are never part of the observation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Literal, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from dressbot.control.resolved_rate import joint_velocities_for_twist
from dressbot.core.errors import InputError, SafetyStop
from dressbot.core.transforms import quat_from_matrix
from dressbot.robots import get_robot
from dressbot.sim.interfaces import CameraInterface, Robot

F64 = NDArray[np.float64]
ActionType = Literal["joint_velocity", "tip_velocity"]
#: eq. (3)'s damping for tip-velocity actions (the glove controllers' default)
TWIST_DAMPING = 0.05
#: bounds of a tip-velocity action: linear [m/s], angular [rad/s]
MAX_TIP_SPEED_M_S = 0.3
MAX_TIP_RATE_RAD_S = 1.0


class EnvTask(Protocol):
    """One episode of a task, built for a seed by the task's factory."""

    #: the robot the env drives (the protocol's own, with its safety monitor)
    robot: Robot
    #: the arms the actions command, in action order
    arm_names: tuple[str, ...]
    #: the task's camera, or None
    camera: CameraInterface | None

    def evaluate(self, with_error: bool) -> tuple[bool, float, str]:
        """``(success, error_m, ending)`` now, by the task's success criterion (evaluation oracle):
        ``error_m`` is the task's distance from success [m] (NaN when not ``with_error`` and the task can
        tell success without it), ``ending`` is ``""`` while the episode can go on, else a name."""
        ...

    def controller(self, robot: Robot) -> Any:
        """Run the paper's own controller against ``robot`` (a lock-step proxy) to its end."""
        ...

    def close(self) -> None: ...


class TaskSpec(Protocol):
    """What the env needs before the first episode: the robot, the arms, the camera image size.

    A spec may also have ``cues: tuple[str, ...]``, the names of the cues a policy can give the person
    (then its episodes have ``cue(name)``, which makes the person act on it at once), and
    ``task_observation_space: dict[str, gymnasium.spaces.Box]``, task fields of the observation (then its
    episodes have ``task_observation() -> dict[str, array]`` with those keys).
    """

    robot_name: str
    arm_names: tuple[str, ...]

    @property
    def control_period_s(self) -> float:
        """The robot's control period [s] (one env step)."""
        ...

    @property
    def image_size(self) -> tuple[int, int] | None:
        """(height, width) of the camera image, or None without a camera."""
        ...

    def build(self, seed: int) -> EnvTask: ...


class DressingEnv(gym.Env[dict[str, NDArray[Any]], F64]):
    """A dressing task as a Gymnasium environment (see the module docstring).

    Args:
        spec: the task (e.g. :class:`dressbot.envs.glove.GloveEnvSpec`).
        action_type: ``"joint_velocity"`` or ``"tip_velocity"``.
        reward: ``"sparse"`` (success only) or ``"dense"`` (plus the error decrease [1/m]).
        camera: include the task camera's RGB image in the observation.
        max_episode_s: truncate after this much simulated time [s].
        render_mode: ``"rgb_array"`` (the task camera's image) or None.
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, spec: TaskSpec, action_type: ActionType = "joint_velocity",
                 reward: Literal["sparse", "dense"] = "sparse", camera: bool = False,
                 max_episode_s: float = 120.0, render_mode: str | None = None) -> None:
        if action_type not in ("joint_velocity", "tip_velocity"):
            raise InputError(f"action_type: {action_type!r} is not one of 'joint_velocity', 'tip_velocity'")
        if reward not in ("sparse", "dense"):
            raise InputError(f"reward: {reward!r} is not one of 'sparse', 'dense'")
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
        if (camera or render_mode) and spec.image_size is None:
            raise InputError(f"{type(spec).__name__} has no camera: camera=True and render_mode need one")
        if not max_episode_s > 0:
            raise InputError(f"max_episode_s: expected > 0, got {max_episode_s}")
        self.spec_task = spec
        self.action_type = action_type
        self.reward_type = reward
        self.use_camera = camera
        self.render_mode = render_mode
        self.max_episode_s = float(max_episode_s)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / spec.control_period_s))}
        self.cues: tuple[str, ...] = tuple(getattr(spec, "cues", ()))
        desc = get_robot(spec.robot_name)
        self._n_joints = {a: len(desc.arms[a].joints) for a in spec.arm_names}
        obs: dict[str, spaces.Space[Any]] = {}
        low_act: list[float] = []
        high_act: list[float] = []
        for a in spec.arm_names:
            joints = desc.arms[a].joints
            n = len(joints)
            obs[f"{a}/q"] = spaces.Box(-np.inf, np.inf, (n,), np.float64)
            obs[f"{a}/qd"] = spaces.Box(-np.inf, np.inf, (n,), np.float64)
            obs[f"{a}/tip_pose"] = spaces.Box(-np.inf, np.inf, (7,), np.float64)
            obs[f"{a}/wrench"] = spaces.Box(-np.inf, np.inf, (6,), np.float64)
            if action_type == "joint_velocity":
                v = [j.velocity_limit_rad_s for j in joints]
                low_act += [-x for x in v]
                high_act += v
            else:
                high = [MAX_TIP_SPEED_M_S] * 3 + [MAX_TIP_RATE_RAD_S] * 3
                low_act += [-x for x in high]
                high_act += high
        low_act += [0.0] * len(self.cues)
        high_act += [1.0] * len(self.cues)
        obs["time"] = spaces.Box(0.0, np.inf, (1,), np.float64)
        task_fields: Mapping[str, spaces.Space[Any]] = getattr(spec, "task_observation_space", {})
        self._task_fields = tuple(task_fields)
        obs.update(task_fields)
        if camera:
            h, w = spec.image_size  # type: ignore[misc]
            obs["camera"] = spaces.Box(0, 255, (h, w, 3), np.uint8)
        self.observation_space = spaces.Dict(obs)  # type: ignore[assignment]
        self.action_space = spaces.Box(np.array(low_act), np.array(high_act), dtype=np.float64)
        self.task: EnvTask | None = None
        self._t0 = 0.0
        self._error_m = 0.0

    # ------------------------------------------------------------------ the episode
    @property
    def robot(self) -> Robot:
        return self._task().robot

    def _task(self) -> EnvTask:
        if self.task is None:
            raise InputError("call reset() before using the environment")
        return self.task

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """Build the episode for ``seed`` (the task's trial seed; a new one from the env's generator if None)."""
        super().reset(seed=seed)
        episode_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        if self.task is not None:
            self.task.close()
            self.task = None
        self.task = self.spec_task.build(episode_seed)
        self._t0 = self.task.robot.now()
        _, self._error_m, _ = self.task.evaluate(self.reward_type == "dense")
        return self._observation(), {"seed": episode_seed,
                                     "error_m": None if np.isnan(self._error_m) else self._error_m}

    def step(self, action: F64) -> tuple[dict[str, NDArray[Any]], float, bool, bool, dict[str, Any]]:
        task = self._task()
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape:
            raise InputError(f"action: expected shape {self.action_space.shape}, got {a.shape}")
        info: dict[str, Any] = {}
        n_cue = len(self.cues)
        for name, value in zip(self.cues, a[len(a) - n_cue:], strict=True):
            if value > 0.5:
                task.cue(name)  # type: ignore[attr-defined]
        try:
            for name, qd in self._joint_velocities(a[:len(a) - n_cue]).items():
                task.robot.arm(name).command_joint_velocities(qd)
        except SafetyStop as exc:
            for name in task.arm_names:
                task.robot.arm(name).halt()
            info.update(ending="safety_stop", safety=str(exc), success=False)
            return self._observation(), 0.0, True, False, info
        task.robot.step()
        ok, err, ending = task.evaluate(self.reward_type == "dense")
        reward = 1.0 if ok else 0.0
        if self.reward_type == "dense":
            reward += self._error_m - err
        self._error_m = err
        t = task.robot.now() - self._t0
        terminated = ok or bool(ending)
        truncated = not terminated and t >= self.max_episode_s - 1e-9
        end = "success" if ok else (ending or ("time_limit" if truncated else ""))
        info.update(success=ok, error_m=None if np.isnan(err) else err, ending=end)
        return self._observation(), float(reward), terminated, truncated, info

    def _joint_velocities(self, action: F64) -> dict[str, F64]:
        out: dict[str, F64] = {}
        k = 0
        robot = self._task().robot
        for name in self._task().arm_names:
            if self.action_type == "joint_velocity":
                n = self._n_joints[name]
                out[name] = action[k:k + n]
                k += n
            else:
                out[name] = joint_velocities_for_twist(robot.arm(name).jacobian(), action[k:k + 6], TWIST_DAMPING)
                k += 6
        return out

    def action_from_commands(self, commands: Mapping[str, F64]) -> F64:
        """The joint-velocity action that sends ``commands`` (arm -> (n,) [rad/s]) and gives no cue (the
        task's own controller cues the person itself, at the same instant); the controller policy's output
        (``action_type="joint_velocity"`` only)."""
        if self.action_type != "joint_velocity":
            raise InputError("the task's own controller commands joint velocities: use action_type='joint_velocity'")
        return np.concatenate([np.asarray(commands[a], dtype=float) for a in self._task().arm_names]
                              + [np.zeros(len(self.cues))])

    def _observation(self) -> dict[str, NDArray[Any]]:
        task = self._task()
        obs: dict[str, NDArray[Any]] = {}
        for name in task.arm_names:
            arm = task.robot.arm(name)
            js = arm.joint_state()
            pose = arm.tip_pose()
            obs[f"{name}/q"] = np.asarray(js.q_rad, dtype=np.float64)
            obs[f"{name}/qd"] = np.asarray(js.qd_rad_s, dtype=np.float64)
            obs[f"{name}/tip_pose"] = np.concatenate([pose.p, quat_from_matrix(pose.R)]).astype(np.float64)
            obs[f"{name}/wrench"] = np.asarray(arm.estimated_wrench(), dtype=np.float64)
        obs["time"] = np.array([max(0.0, task.robot.now() - self._t0)], dtype=np.float64)
        if self._task_fields:
            obs.update(task.task_observation())  # type: ignore[attr-defined]
        if self.use_camera:
            obs["camera"] = self._image()
        return obs

    def _image(self) -> NDArray[np.uint8]:
        cam = self._task().camera
        assert cam is not None  # checked in __init__
        return np.ascontiguousarray(cam.rgb(), dtype=np.uint8)

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array":
            return None
        return self._image()

    def close(self) -> None:
        if self.task is not None:
            self.task.close()
            self.task = None


def make_env_factory(spec_factory: Callable[..., TaskSpec]) -> Callable[..., DressingEnv]:
    """A Gymnasium entry point: keyword arguments of the task spec and of :class:`DressingEnv` are split by
    name (``action_type``, ``reward``, ``camera``, ``max_episode_s``, ``render_mode`` go to the env)."""
    env_keys = ("action_type", "reward", "camera", "max_episode_s", "render_mode")

    def make(**kwargs: Any) -> DressingEnv:
        env_kw = {k: kwargs.pop(k) for k in env_keys if k in kwargs}
        return DressingEnv(spec_factory(**kwargs), **env_kw)

    return make


__all__ = ["DressingEnv", "EnvTask", "TaskSpec", "make_env_factory"]

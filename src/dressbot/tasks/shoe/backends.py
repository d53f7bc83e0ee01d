"""The robots of the shoe assistant: the MuJoCo WAM world or the kinematic WAM, behind the robot protocol.

Both give a :class:`~dressbot.tasks.shoe.motion.ShoeMotion` over a robot-protocol WAM, so the session,
the study and ``dressbot shoe assist`` run the same task code on either (``--robot sim|kinematic``):

- ``sim``: :class:`~dressbot.sim.MujocoRobot` in the seed 002 scene (:func:`~dressbot.tasks.shoe.scene.build_scene`);
  the shoes are free bodies declared graspable, so closing the gripper at a marker welds that shoe.
- ``kinematic``: :class:`~dressbot.sim.KinematicRobot` (ideal joint integration, poses from the WAM's
  kinematic model) with the shoes as :class:`~dressbot.tasks.shoe.rigid_shoes.RigidShoes`.

A backend is built once and :meth:`reset` before every trial (the study keeps one per worker process).
Everything here that touches ``robot.sim`` is simulator set-up (reset, teleport, posing the user) or
the named oracle ``carried_shoe`` (which shoe the gripper really carries, for scoring only).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dressbot.core.checks import check_choice
from dressbot.tasks.shoe.config import AssistConfig
from dressbot.tasks.shoe.motion import ShoeMotion

if TYPE_CHECKING:
    from dressbot.tasks.shoe.rigid_shoes import RigidShoes
    from dressbot.tasks.shoe.scene import HangingShoes, ShoeScene

#: robot backends of every ``dressbot shoe`` command (``ros``: :class:`~dressbot.tasks.shoe.remote.RosShoeBackend`)
ROBOTS = ("sim", "kinematic", "ros")
#: earlier names that still work (``--robot mujoco`` of the study)
ROBOT_ALIASES = {"mujoco": "sim"}
#: the shoes settle on the platform for this long after a (re)build [s]
SETTLE_S = 0.1


def robot_choice(name: str) -> str:
    """``"sim"`` or ``"kinematic"`` (accepting the aliases); raises ``InputError`` otherwise."""
    return check_choice(ROBOT_ALIASES.get(name, name), "robot", ROBOTS)


def _settle(robot: Any, duration_s: float) -> None:
    for _ in range(max(1, int(math.ceil(duration_s / robot.control_period_s - 1e-9)))):
        robot.step()


def settled_scene(config: AssistConfig, timestep_s: float = 0.002, control_period_s: float = 0.01,
                  with_user: bool = True, hanging: HangingShoes | None = None) -> tuple[ShoeScene, Any]:
    """The seed 002 scene and its MuJoCo WAM (at the WAM's home) after the shoes settled (``hanging``:
    the shoes on their ribbons, :func:`~dressbot.tasks.shoe.scene.build_scene`)."""
    from dressbot.sim import MujocoRobot
    from dressbot.tasks.shoe.scene import build_scene

    scene = build_scene(config.scene, with_user=with_user, timestep_s=timestep_s, hanging=hanging)
    robot = MujocoRobot(scene.world, "wam", control_period_s=control_period_s)
    _settle(robot, SETTLE_S)
    return scene, robot


class SimShoeBackend:
    """The MuJoCo WAM in the seed 002 scene.

    Args:
        config: the assistant's configuration (scene, motion).
        timestep_s: physics timestep [s]; control_period_s: the robot's control period [s].
    """

    name = "sim"

    def __init__(self, config: AssistConfig, timestep_s: float = 0.002, control_period_s: float = 0.01,
                 hanging: HangingShoes | None = None) -> None:
        self.config = config
        self._steps = (timestep_s, control_period_s)
        self.hanging = hanging
        self._build()

    def _build(self) -> None:
        self.scene, self.robot = settled_scene(self.config, *self._steps, hanging=self.hanging)
        self.motion = ShoeMotion(self.robot, self.config.motion, carried_oracle=self.carried_shoe)
        self.robot.sim.teleport("arm", self.motion.q_home)

    def fit_hanging_shoes(self, hanging: HangingShoes, config: AssistConfig | None = None) -> None:
        """Hang the shoes on their ribbons in MuJoCo, sized for this foot (``tasks.shoe.hanging_shoe``), in
        the scene of ``config`` (default: the backend's); rebuilds the world when either differs from the
        current one (set-up before a trial: the experimenter brings the participant's shoes). Get
        :attr:`motion` again afterwards."""
        config = config or self.config
        if hanging != self.hanging or config != self.config:
            self.robot.close()
            self.hanging = hanging
            self.config = config
            self._build()

    def push_foot_in(self, error_xy_m: tuple[float, float], wait_s: float) -> str:
        """The participant's foot pushed into the shoe the gripper carries by its ribbon, in MuJoCo
        (``hanging_shoe.push_foot_in``); returns the outcome (``"on"``, ``"dropped"``, ``"not_on"``).

        Raises:
            InputError: the shoes do not hang in this world, or the gripper carries none.
        """
        from dressbot.core.errors import InputError
        from dressbot.tasks.shoe.hanging_shoe import push_foot_in

        if self.hanging is None:
            raise InputError("push_foot_in: the shoes do not hang on ribbons in this world (fit_hanging_shoes)")
        color = self.carried_shoe()
        if color is None:
            raise InputError("push_foot_in: the gripper carries no shoe")
        h = self.hanging
        return push_foot_in(self.robot, color, h.shoe, h.foot_length_m, h.foot_radius_m, error_xy_m, wait_s).value

    def carried_shoe(self) -> str | None:
        """Oracle (simulator truth, for scoring): the colour of the shoe welded to the gripper."""
        body = self.robot.sim.world.arm("arm").grasped
        return str(body).removeprefix("shoe_") if body else None

    def reset(self, seed: int | None = None) -> None:
        """Shoes back on the platform, gripper open, arm at the assistant's home, logs cleared, and a
        safety stop of the last trial cleared (the experimenter's reset between trials); with ``seed``, the
        robot's noise streams restart from it (the trial then does not depend on the ones before)."""
        self.robot.safety.reset()
        self.robot.sim.world.reset(seed)
        self.robot.sim.teleport("arm", self.motion.q_home)
        self.robot.step()  # the shoes settle on the platform (one control period)
        self.motion.clear_log()

    def pose_user(self, positions: dict[str, float]) -> None:
        """Show the simulated user's joint positions in the world (set-up; the skeleton is simulated)."""
        self.robot.sim.set_joint_positions(positions)

    def close(self) -> None:
        self.robot.close()


class KinematicShoeBackend:
    """The kinematic WAM (the ablation without arm dynamics), the shoes as rigid grasp points.

    Args:
        config: the assistant's configuration (scene geometry for the base and the shoes, motion).
        control_period_s: the robot's control period [s].
    """

    name = "kinematic"

    def __init__(self, config: AssistConfig, control_period_s: float = 0.01) -> None:
        from dressbot.sim import KinematicRobot
        from dressbot.tasks.shoe.rigid_shoes import RigidShoes

        self.config = config
        self.robot = KinematicRobot("wam", base_pos=(0.0, 0.0, config.scene.robot_base_z_m),
                                    control_period_s=control_period_s)
        self.shoes: RigidShoes = RigidShoes(self._shoe_points())
        self.robot.sim.add_garment(self.shoes)
        self.motion = ShoeMotion(self.robot, config.motion, carried_oracle=self.carried_shoe)
        self.robot.sim.teleport("arm", self.motion.q_home)

    def _shoe_points(self) -> dict[str, np.ndarray]:
        base = self.robot.base_pose()
        return {c: base.p + base.R @ np.asarray(p, dtype=float) for c, p in self.config.scene.shoe_positions().items()}

    def carried_shoe(self) -> str | None:
        """Oracle (simulator truth, for scoring): the colour of the shoe the gripper carries."""
        return self.shoes.held("arm")

    def reset(self, seed: int | None = None) -> None:
        """Shoes back on the platform, gripper open, arm at the assistant's home, logs cleared, and a
        safety stop of the last trial cleared (the experimenter's reset between trials); the clock back to
        0 and, with ``seed``, the robot's noise streams restarted from it (as the MuJoCo backend's)."""
        self.robot.safety.reset()
        self.robot.sim.reset(seed)
        self.robot.arm("arm").open_gripper()
        self.robot.sim.teleport("arm", self.motion.q_home)
        self.robot.step()  # the shoes model sees the open gripper and lets go
        self.shoes.positions = self._shoe_points()
        self.motion.clear_log()

    def pose_user(self, positions: dict[str, float]) -> None:
        """No world to show the user in."""

    def close(self) -> None:
        self.robot.close()


ShoeBackend = SimShoeBackend | KinematicShoeBackend


def make_backend(robot: str, config: AssistConfig, timestep_s: float = 0.002,
                 control_period_s: float = 0.01) -> ShoeBackend:
    """The ``robot`` backend (``"sim"``/``"kinematic"`` or an alias) for ``config``."""
    kind = robot_choice(robot)
    if kind == "sim":
        return SimShoeBackend(config, timestep_s, control_period_s)
    if kind == "ros":
        from dressbot.tasks.shoe.remote import RosShoeBackend

        return RosShoeBackend(config, timestep_s, control_period_s)  # type: ignore[return-value]
    return KinematicShoeBackend(config, control_period_s)

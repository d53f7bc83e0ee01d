"""The MuJoCo backend of the robot protocol: Baxter or the WAM in a :class:`~dressbot.sim.world.World`.

:class:`MujocoRobot` adapts the world's :class:`~dressbot.sim.world.SimArm` objects (which already
implement :class:`~dressbot.sim.interfaces.Arm`) to :class:`~dressbot.sim.interfaces.Robot`: one
control period per :meth:`MujocoRobot.step`, the real robot's command timeout, the base pose from the
scene, and the shared :func:`~dressbot.sim.motion.move_joints`. Simulator-only conveniences are on
:attr:`MujocoRobot.sim` (:class:`SimulatorAccess`), which a real-robot adapter does not have.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import ConfigError, InputError
from dressbot.sim.interfaces import GarmentCoupling, Pose
from dressbot.sim.robot_base import CONTROL_PERIOD_S, RobotBase

if TYPE_CHECKING:
    from dressbot.sim.world import SimArm, World

F64 = NDArray[np.float64]

def control_substeps(control_period_s: float, timestep_s: float) -> int:
    """Physics steps per control period; the period must be a whole multiple of the timestep."""
    if not control_period_s > 0:
        raise ConfigError(f"control_period_s: expected > 0, got {control_period_s}")
    n = int(round(control_period_s / timestep_s))
    if n < 1 or abs(n * timestep_s - control_period_s) > 1e-9 * max(1.0, control_period_s):
        raise ConfigError(f"control_period_s = {control_period_s} s is not a multiple of the physics timestep "
                          f"{timestep_s} s")
    return n


class SimulatorAccess:
    """What only a simulator offers (scene set-up, garment couplings, truth); ``Robot.sim`` is None on
    real robots, so code that needs this names the simulator explicitly."""

    def __init__(self, robot: MujocoRobot) -> None:
        self._robot = robot
        self.world: World = robot.world

    def teleport(self, arm: str, q_rad: ArrayLike) -> None:
        """Set ``arm``'s joints to ``q_rad`` (n,) [rad] at rest (scene set-up, not control)."""
        self._robot.arm(arm).set_q(q_rad)

    def add_garment(self, garment: GarmentCoupling) -> None:
        """Register a garment model with the world (advanced by its step, forces on the grippers)."""
        self.world.add_garment(garment)

    def true_external_force(self, arm: str) -> F64:
        """The true external force (3,) [N] on ``arm``'s grasp point (oracle; not on a real robot)."""
        return self._robot.arm(arm).external_force

    def person_contact_force_n(self, arm: str) -> float:
        """Contact force [N] between ``arm`` and the people in the world now (oracle; MuJoCo contacts)."""
        return self._robot.arm(arm).person_contact_force_n()

    def set_joint_positions(self, positions: Mapping[str, float]) -> None:
        """Pose scene joints kinematically (people, mannequins) [rad or m]."""
        self.world.set_joint_positions(positions)


class MujocoRobot(RobotBase["SimArm"]):
    """Robot protocol over the arms of one robot in a MuJoCo world.

    Args:
        world: the compiled world.
        robot: ``"baxter"`` or ``"wam"`` (default: the world's only robot).
        control_period_s: period of :meth:`step` [s] (a multiple of the world's timestep).
    """

    def __init__(self, world: World, robot: str | None = None, control_period_s: float = CONTROL_PERIOD_S) -> None:
        names = list(world.safety_monitors)
        if robot is None:
            if len(names) != 1:
                raise InputError(f"the world holds robots {names}: name the one to drive")
            robot = names[0]
        if robot not in world.safety_monitors:
            raise InputError(f"no robot {robot!r} in this world; robots: {', '.join(names) or 'none'}")
        self.world = world
        self._identify(robot, control_period_s)
        self.safety = world.safety_monitors[robot]
        self._substeps = control_substeps(self.control_period_s, world.timestep_s)
        self.arms: dict[str, SimArm] = {n: world.arm(n) for n in self.description.arms}
        for arm in self.arms.values():
            arm.command_timeout_s = self.command_timeout_s
        self._sim = SimulatorAccess(self)


    def base_pose(self) -> Pose:
        return self.world.body_pose(self.description.base_body)

    def now(self) -> float:
        return self.world.time_s

    def step(self) -> None:
        """Advance the physics by one control period."""
        self.world.step(self._substeps)



    @property
    def sim(self) -> SimulatorAccess:
        return self._sim

    def close(self) -> None:
        self.world.close()


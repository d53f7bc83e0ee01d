"""Blocking joint-space moves over the robot protocol, shared by every backend.

:func:`move_joints` is the one implementation of :meth:`~dressbot.sim.interfaces.Robot.move_joints`: a
synchronised minimum-jerk (quintic) profile in joint space, sent as joint velocities once per control
period through :meth:`~dressbot.sim.interfaces.Arm.command_joint_velocities` (so the safety monitor sees
every command), with a proportional correction towards the profile so that servo lag does not
accumulate, then a short settle. It only uses protocol methods, so it runs unchanged on a real robot.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.trajectory import minimum_jerk, minimum_jerk_rate
from dressbot.core.checks import check_array
from dressbot.core.errors import InputError

if TYPE_CHECKING:
    from dressbot.sim.interfaces import MoveResult, Robot

F64 = NDArray[np.float64]

#: peak of the minimum-jerk rate relative to the mean speed (ds/du at u = 1/2)
MIN_JERK_PEAK = 1.875
#: fraction of the joint speed limits a move is planned at when no duration is given
DEFAULT_SPEED_FRACTION = 0.5
#: gain pulling the command towards the profile position [1/s]
TRACKING_GAIN_PER_S = 5.0
#: a move has reached its target when every joint is this close [rad]
REACHED_TOLERANCE_RAD = 0.002
#: longest settle after the profile ends [s]
SETTLE_TIMEOUT_S = 1.0


def move_joints(robot: Robot, targets_rad: Mapping[str, ArrayLike], duration_s: float | None = None,
                should_stop: Callable[[], bool] | None = None) -> MoveResult:
    """Move the named arms of ``robot`` to ``targets_rad`` along one synchronised minimum-jerk profile.

    Args:
        robot: any robot-protocol implementation.
        targets_rad: joint vector (n,) [rad] per arm name; arms not named are held.
        duration_s: duration of the profile [s]; None plans it from the largest joint displacement at
            ``DEFAULT_SPEED_FRACTION`` of that joint's speed limit.
        should_stop: polled once per control period; True halts every arm and returns early.

    Raises:
        InputError: unknown arm, wrong shape, non-finite target, or a target outside the joint limits.
        SafetyStop: the safety monitor tripped (the arms hold).
    """
    from dressbot.sim.interfaces import MoveResult

    dt = float(robot.control_period_s)
    goals: dict[str, F64] = {}
    starts: dict[str, F64] = {}
    for name, target in targets_rad.items():
        arm = robot.arm(name)
        q_goal = check_array(target, f"targets_rad[{name!r}]", shape=(len(arm.joint_names),))
        lim = arm.limits
        if np.any(q_goal < lim.lower_rad - 1e-9) or np.any(q_goal > lim.upper_rad + 1e-9):
            bad = [arm.joint_names[i] for i in np.flatnonzero((q_goal < lim.lower_rad) | (q_goal > lim.upper_rad))]
            raise InputError(f"move_joints: target of arm {name!r} outside the joint limits at {', '.join(bad)}")
        goals[name] = q_goal
        starts[name] = arm.q()
    if duration_s is None:
        need = [MIN_JERK_PEAK * np.abs(goals[n] - starts[n])
                / (DEFAULT_SPEED_FRACTION * robot.arm(n).limits.velocity_rad_s) for n in goals]
        duration_s = float(max((float(np.max(x)) for x in need), default=0.0))
    if not np.isfinite(duration_s) or duration_s < 0:
        raise InputError(f"move_joints: duration_s must be finite and >= 0, got {duration_s}")
    k = max(1, int(np.ceil(duration_s / dt - 1e-9)))
    T = k * dt
    others = [a for n, a in robot.arms.items() if n not in goals]
    t0 = robot.now()
    interrupted = False
    for i in range(1, k + 1):
        if should_stop is not None and should_stop():
            interrupted = True
            break
        u = i / k
        for name, q_goal in goals.items():
            arm = robot.arm(name)
            delta = q_goal - starts[name]
            q_ref = starts[name] + minimum_jerk(u) * delta
            v_ref = minimum_jerk_rate(u - 0.5 / k) * delta / T
            arm.command_joint_velocities(v_ref + TRACKING_GAIN_PER_S * (q_ref - arm.q()))
        for arm in others:
            arm.command_joint_velocities(np.zeros(len(arm.joint_names)))
        robot.step()
    if not interrupted:
        settle = 0.0
        while settle < SETTLE_TIMEOUT_S:
            err = max((float(np.max(np.abs(goals[n] - robot.arm(n).q()))) for n in goals), default=0.0)
            if err < REACHED_TOLERANCE_RAD:
                break
            if should_stop is not None and should_stop():
                interrupted = True
                break
            for name, q_goal in goals.items():
                robot.arm(name).command_joint_velocities(TRACKING_GAIN_PER_S * (q_goal - robot.arm(name).q()))
            robot.step()
            settle += dt
    # the error at the end of the move, before the hold (on a real robot a state read after it may already
    # show motion in flight)
    err = max((float(np.max(np.abs(goals[n] - robot.arm(n).q()))) for n in goals), default=0.0)
    for arm in robot.arms.values():
        arm.halt()
    return MoveResult(err < REACHED_TOLERANCE_RAD, robot.now() - t0, err, interrupted)

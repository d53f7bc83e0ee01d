"""Joint goals and a safe order of arm moves for one step of Table I (seed 003, §IV-B).

Each step's gripper goals (robot frame) become joint goals by IK through the robot's own kinematic
model (:func:`~dressbot.control.ik.solve_ik_for_robot`), gripper pointing down, position-only if that
fails. The two arms must keep ``min_arm_distance_m`` between their links (elbow outwards) on the whole
planned joint path (each move is a minimum-jerk joint interpolation): both arms together, else one
after the other, else the left goal moves away from the right arm and the check is repeated.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.ik import IKConfig, IKResult, solve_ik_for_robot
from dressbot.control.trajectory import minimum_jerk
from dressbot.core.errors import SafetyStop, UnreachableError
from dressbot.sim.interfaces import Robot
from dressbot.tasks.jacket.plan import JacketPlan, PlanStep

F64 = NDArray[np.float64]

#: samples of the min-jerk path per leg on which the arm distance is checked
PATH_SAMPLES = 11
#: left goals moved away (and checked) before the step is given up
LEFT_ADJUST_TRIES = 3

#: an order of moves: groups of arms that move together, one group after the other
Schedule = list[tuple[str, ...]]
#: distance [m] between the arms' links at joint vectors (q_left, q_right)
ArmDistance = Callable[[F64, F64], float]


def gripper_down() -> F64:
    """Gripper z axis pointing down, fingers across (the orientation constraint of §IV-B), robot frame."""
    return np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def to_world(robot: Robot, p_robot_m: ArrayLike) -> F64:
    """A point (3,) [m] of the robot base frame in the world (through ``robot.base_pose()``)."""
    base = robot.base_pose()
    out: F64 = base.R @ np.asarray(p_robot_m, dtype=float) + base.p
    return out


def to_robot(robot: Robot, p_world_m: ArrayLike) -> F64:
    """A world point (3,) [m] in the robot base frame."""
    base = robot.base_pose()
    out: F64 = base.R.T @ (np.asarray(p_world_m, dtype=float) - base.p)
    return out


class StepGoals(NamedTuple):
    """Joint goals (n,) [rad] of the arms that move in one step, and whether IK fell back to position only."""

    q_rad: dict[str, F64]
    position_only: tuple[str, ...]


def step_goals(robot: Robot, step: PlanStep, config: IKConfig) -> StepGoals:
    """IK for the grippers that move in ``step``: pointing down, else position only.

    Raises:
        UnreachableError: a gripper goal is out of reach even without the orientation.
    """
    R_down = robot.base_pose().R @ gripper_down()
    goals: dict[str, F64] = {}
    position_only: list[str] = []
    for name, p in (("left", step.left), ("right", step.right)):
        if p is None:
            continue
        p_world = to_world(robot, p)
        try:
            ik = solve_ik_for_robot(robot, name, p_world, R_down, config=config, raise_on_failure=True)
        except UnreachableError:
            position_only.append(name)
            try:
                ik = solve_ik_for_robot(robot, name, p_world, None, config=config, raise_on_failure=True)
            except UnreachableError as exc:
                raise UnreachableError(f"step {step.step}: {name} gripper cannot reach {np.round(p, 3).tolist()} "
                                       f"(robot frame): {exc}", hint=exc.hint) from None
        goals[name] = np.asarray(ik.q_rad, dtype=float)
    return StepGoals(goals, tuple(position_only))


def path_min_distance(distance: ArmDistance, a: dict[str, F64], b: dict[str, F64],
                      samples: int = PATH_SAMPLES) -> float:
    """Smallest arm distance [m] on ``samples`` points of the min-jerk joint path from ``a`` to ``b``."""
    return min(distance(a["left"] + minimum_jerk(s) * (b["left"] - a["left"]),
                        a["right"] + minimum_jerk(s) * (b["right"] - a["right"]))
               for s in np.linspace(0.0, 1.0, samples))


def safe_schedule(distance: ArmDistance, q_cur: dict[str, F64], ql: F64, qr: F64,
                  margin_m: float) -> tuple[Schedule | None, float]:
    """First order of moves (together, left first, right first) whose joint paths keep ``margin_m``.

    Returns:
        The schedule (None if no order keeps the margin) and the smallest distance on its path [m]
        (of the best order when none keeps the margin).
    """
    end = {"left": ql, "right": qr}
    mid_l = {"left": ql, "right": q_cur["right"]}
    mid_r = {"left": q_cur["left"], "right": qr}
    options: list[tuple[Schedule, list[tuple[dict[str, F64], dict[str, F64]]]]] = [
        ([("left", "right")], [(q_cur, end)]),
        ([("left",), ("right",)], [(q_cur, mid_l), (mid_l, end)]),
        ([("right",), ("left",)], [(q_cur, mid_r), (mid_r, end)])]
    best = 0.0
    for sched, legs in options:
        d = min(path_min_distance(distance, a, b) for a, b in legs)
        best = max(best, d)
        if d >= margin_m:
            return sched, d
    return None, best


class StepMotion(NamedTuple):
    """The planned motion of one step: joint goals of both arms, the order of moves, the smallest arm
    distance on the planned path [m], and the path distances [m] of the goals rejected before it (one per
    move of the left goal)."""

    goals: dict[str, F64]
    schedule: Schedule
    path_min_distance_m: float
    rejected_m: tuple[float, ...]


def plan_step_motion(robot: Robot, plan: JacketPlan, step: PlanStep, goals: StepGoals, distance: ArmDistance,
                     margin_m: float, config: IKConfig) -> StepMotion:
    """Order the moves of ``step`` so that the arms keep ``margin_m``; move the left goal away if needed.

    If no order keeps the margin, the left goal goes ``0.3 k`` of the way towards the step-1 left goal
    (the left shoulder area) and ``0.03 k`` m higher on try ``k`` = 1..``LEFT_ADJUST_TRIES``
    (position-only IK, best effort: its joint vector is used even if not converged).

    Raises:
        SafetyStop: no motion keeps the margin (reason ``min_arm_distance``).
    """
    q_cur = {n: robot.arm(n).q() for n in ("left", "right")}
    ql = goals.q_rad.get("left", q_cur["left"])
    qr = goals.q_rad.get("right", q_cur["right"])
    schedule, d_path = safe_schedule(distance, q_cur, ql, qr, margin_m)
    rejected: list[float] = []
    while schedule is None and step.left is not None and len(rejected) < LEFT_ADJUST_TRIES:
        rejected.append(d_path)
        tries = len(rejected)
        l_area = np.asarray(plan.steps[0].left, dtype=float)
        frac = min(1.0, 0.3 * tries)
        new_left = step.left + frac * (l_area - step.left) + np.array([0.0, 0.0, 0.03 * tries])
        ik: IKResult = solve_ik_for_robot(robot, "left", to_world(robot, new_left), None, config=config)
        ql = np.asarray(ik.q_rad, dtype=float)
        schedule, d_path = safe_schedule(distance, q_cur, ql, qr, margin_m)
    if schedule is None:
        raise SafetyStop(f"step {step.step}: no arm motion keeps {margin_m} m between the arms "
                         f"(best {d_path:.3f} m)", reason="min_arm_distance")
    return StepMotion({"left": ql, "right": qr}, schedule, d_path, tuple(rejected))

"""Forward kinematics of a robot description on its own MuJoCo model (base frame = world origin)."""

from __future__ import annotations

from functools import lru_cache

import mujoco
from numpy.typing import ArrayLike

from dressbot.core.checks import check_array
from dressbot.core.transforms import quat_from_matrix
from dressbot.robots.description import get_robot


@lru_cache(maxsize=4)
def _model(robot: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(get_robot(robot).mjcf())


def hand_pose(robot: str, q_rad: ArrayLike, arm: str | None = None, site: str | None = None) -> dict[str, list[float]]:
    """Pose of the hand frame (Baxter ``<arm>_hand``; WAM toolplate) in the robot base frame.

    Args:
        robot: ``"baxter"`` or ``"wam"``.
        q_rad: the arm's joint vector (7,) [rad]; other joints at zero.
        arm: arm name (required for Baxter).
        site: another site to report instead of the hand frame.

    Returns:
        ``{"position": [x, y, z], "quaternion_wxyz": [w, x, y, z]}`` [m].
    """
    desc = get_robot(robot)
    a = desc.arm(arm)
    q = check_array(q_rad, "q", shape=(len(a.joints),))
    for j, v in zip(a.joints, q, strict=True):
        if v < j.lower_rad - 1e-9 or v > j.upper_rad + 1e-9:
            from dressbot.core.errors import InputError

            raise InputError(f"q: joint {j.name} = {v:.4f} rad is outside its limits "
                             f"[{j.lower_rad:.4f}, {j.upper_rad:.4f}]")
    model = _model(desc.name)
    data = mujoco.MjData(model)
    for jn, v in zip(a.joint_names, q, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(jn).id]] = v
    mujoco.mj_kinematics(model, data)
    s = data.site(site or a.hand_site)
    quat = quat_from_matrix(s.xmat.reshape(3, 3))
    return {"position": [float(x) for x in s.xpos], "quaternion_wxyz": [float(x) for x in quat]}


def joint_table(robot: str) -> list[dict[str, object]]:
    """One row per joint: arm, name, limits [rad], velocity [rad/s], effort [N m]."""
    desc = get_robot(robot)
    return [
        {"arm": a.name, "joint": j.name, "lower_rad": j.lower_rad, "upper_rad": j.upper_rad,
         "velocity_rad_s": j.velocity_limit_rad_s, "effort_nm": j.effort_limit_nm}
        for a in desc.arms.values() for j in a.joints
    ]


__all__ = ["hand_pose", "joint_table"]


"""A robot's own kinematic model: its compiled stand-alone MuJoCo model (base frame = model origin), and
forward kinematics and Jacobians in the base frame at any joint vector.

This is what a real-robot adapter has too (Baxter publishes the end-point pose but not the Jacobian; the
WAM adapter computes both from the DH table), so IK, the kinematic backend and the ROS adapter use it
rather than a simulated world: :class:`RobotKinematics` evaluates the stand-alone model without a scene.
"""

from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.geometry import Pose
from dressbot.robots.description import RobotDescription, get_robot

F64 = NDArray[np.float64]


@lru_cache(maxsize=4)
def robot_model(robot: str) -> mujoco.MjModel:
    """The stand-alone model of ``robot`` (``"baxter"``/``"wam"``); treat it as read-only."""
    return mujoco.MjModel.from_xml_string(get_robot(robot).mjcf())


class RobotKinematics:
    """Forward kinematics and grasp-point Jacobians of one robot, base frame.

    Args:
        robot: ``"baxter"`` or ``"wam"``.
    """

    def __init__(self, robot: str) -> None:
        self.description: RobotDescription = get_robot(robot)
        self.name = self.description.name
        self.model = robot_model(self.name)
        self._data = mujoco.MjData(self.model)
        m = self.model
        # an arm's qpos and dof addresses: slices where consecutive (they are for every robot here), so the
        # per-step reads and writes are views, not fancy-indexed copies (the same elements)
        self._qadr: dict[str, slice | NDArray[np.int64]] = {}
        self._dadr: dict[str, slice | NDArray[np.int64]] = {}
        self._n: dict[str, int] = {}
        self._site: dict[str, int] = {}
        for name, arm in self.description.arms.items():
            self._qadr[name] = address_index([int(m.jnt_qposadr[m.joint(j).id]) for j in arm.joint_names])
            self._dadr[name] = address_index([int(m.jnt_dofadr[m.joint(j).id]) for j in arm.joint_names])
            self._n[name] = len(arm.joint_names)
            self._site[name] = int(m.site(arm.tip_site).id)
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))

    def _pose(self, arm: str, q_rad: ArrayLike) -> None:
        if arm not in self._qadr:
            raise KeyError(f"{self.name} has no arm {arm!r}; arms: {', '.join(self._qadr)}")
        q = check_array(q_rad, "q_rad", shape=(self._n[arm],))
        self._data.qpos[self._qadr[arm]] = q
        mujoco.mj_kinematics(self.model, self._data)
        mujoco.mj_comPos(self.model, self._data)

    def tip_pose(self, arm: str, q_rad: ArrayLike) -> Pose:
        """Grasp-point pose of ``arm`` at joints ``q_rad`` (n,) [rad], base frame."""
        self._pose(arm, q_rad)
        s = self._site[arm]
        return Pose(self._data.site_xpos[s].copy(), self._data.site_xmat[s].reshape(3, 3).copy())

    def tip_pose_and_jacobian(self, arm: str, q_rad: ArrayLike) -> tuple[Pose, F64]:
        """Grasp-point pose and geometric Jacobian (6, n), rows [linear; angular], base frame."""
        self._pose(arm, q_rad)
        s = self._site[arm]
        mujoco.mj_jacSite(self.model, self._data, self._jacp, self._jacr, s)
        d = self._dadr[arm]
        J = np.empty((6, self._n[arm]))
        J[:3] = self._jacp[:, d]
        J[3:] = self._jacr[:, d]
        return Pose(self._data.site_xpos[s].copy(), self._data.site_xmat[s].reshape(3, 3).copy()), J


def address_index(addresses: list[int]) -> slice | NDArray[np.int64]:
    """qpos or dof addresses as a slice when they are consecutive (they are for every robot arm here), else
    as an index array: the same elements, read as views instead of copies in the per-step code."""
    if addresses == list(range(addresses[0], addresses[0] + len(addresses))):
        return slice(addresses[0], addresses[0] + len(addresses))
    return np.array(addresses, dtype=np.int64)

"""Visual proxies of reduced-order models in a world: painted capsules a camera sees.

A reduced-order garment has no MuJoCo body; to be seen by the simulated cameras it is drawn as
*proxies*, mocap capsules without collision (``contype = conaffinity = 0``) whose pose and size are set
from the model's state just before an image is taken:

* :func:`capsule_proxies_xml` gives the MJCF of the proxy bodies (add it with ``SceneBuilder.add_body_xml``);
* :class:`CapsuleProxies` places them in a compiled :class:`~dressbot.sim.world.World`;
* :class:`ProxyCamera` wraps a world camera (a :class:`~dressbot.sim.interfaces.CameraInterface`) so that
  every image first brings the proxies up to date from a callback;
* :func:`model_with_proxies_hidden` and :func:`joint_positions` serve episode recording (a replay from
  ``qpos`` cannot pose mocap bodies, so the stored model hides them).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.errors import InputError
from dressbot.core.geometry import cross3, vector_norm
from dressbot.core.transforms import quat_from_orthonormal_matrix

if TYPE_CHECKING:
    from dressbot.sim.world import World

F64 = NDArray[np.float64]

#: a capsule proxy's pose and size: end points p0, p1 (3,) [m] and radius [m]
Capsule = tuple[ArrayLike, ArrayLike, float]


def capsule_proxies_xml(rgba: Mapping[str, Sequence[float]], prefix: str = "p_", radius_m: float = 0.01,
                        half_length_m: float = 0.02) -> str:
    """MJCF ``<body>`` elements of mocap capsule proxies, one per name, in colour ``rgba[name]`` (4 values).

    Body ``{prefix}{name}`` holds geom ``{prefix}g_{name}``; the initial size is replaced at the first
    :meth:`CapsuleProxies.place`.
    """
    parts = []
    for name, c in rgba.items():
        if len(c) != 4:
            raise InputError(f"rgba[{name!r}]: expected 4 values, got {len(c)}")
        col = " ".join(f"{float(v):.4f}" for v in c)
        parts.append(f'<body name="{prefix}{name}" mocap="true"><geom name="{prefix}g_{name}" type="capsule" '
                     f'size="{radius_m} {half_length_m}" rgba="{col}" contype="0" conaffinity="0"/></body>')
    return "".join(parts)


def _quat_z_to(d: F64) -> F64:
    """Quaternion (w, x, y, z) of a frame whose z axis points along ``d``."""
    z = d / max(vector_norm(d), 1e-12)
    a = (1.0, 0.0, 0.0) if abs(z[0]) < 0.9 else (0.0, 1.0, 0.0)
    x = cross3(a, z)
    x /= vector_norm(x)
    y = cross3(z, x)
    return quat_from_orthonormal_matrix(np.column_stack([x, y, z]))  # orthonormal: unit z, x and y = z x x


class CapsuleProxies:
    """The capsule proxies of :func:`capsule_proxies_xml` in a compiled world.

    Args:
        world: the world holding them.
        names: the proxies' names (without the prefix).
        prefix: the prefix given to :func:`capsule_proxies_xml`.
    """

    #: shortest half-length a proxy is drawn with [m] (a zero-length capsule has no axis)
    MIN_HALF_LENGTH_M = 1e-3

    def __init__(self, world: World, names: Sequence[str], prefix: str = "p_") -> None:
        self.world = world
        m = world.model
        self._mocap: dict[str, int] = {}
        self._geom: dict[str, int] = {}
        for n in names:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{prefix}{n}")
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{prefix}g_{n}")
            if bid < 0 or gid < 0 or int(m.body_mocapid[bid]) < 0:
                raise InputError(f"no capsule proxy {prefix}{n!r} in this world (add capsule_proxies_xml to the scene)")
            self._mocap[n] = int(m.body_mocapid[bid])
            self._geom[n] = gid

    def place(self, capsules: Mapping[str, Capsule]) -> None:
        """Pose and size the named proxies (end points and radius), then update the world's kinematics."""
        m, d = self.world.model, self.world.data
        for name, (p0, p1, radius) in capsules.items():
            if name not in self._mocap:
                raise InputError(f"no capsule proxy {name!r}; proxies: {', '.join(self._mocap)}")
            a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
            mid = self._mocap[name]
            d.mocap_pos[mid] = 0.5 * (a + b)
            d.mocap_quat[mid] = _quat_z_to(b - a)
            m.geom_size[self._geom[name]] = (float(radius), max(0.5 * vector_norm(b - a),
                                                                 self.MIN_HALF_LENGTH_M), 0.0)
        # mocap poses enter body positions (and so the rendered scene) through the kinematics
        mujoco.mj_kinematics(m, d)


class ProxyCamera:
    """A world camera whose images first update the proxies: :class:`~dressbot.sim.interfaces.CameraInterface`.

    Args:
        camera: the world camera (``World.camera(name)``).
        before_image: called before every image (e.g. ``lambda: proxies.place(garment_capsules())``).
    """

    def __init__(self, camera: Any, before_image: Callable[[], None]) -> None:
        self._camera = camera
        self._before = before_image
        self.name: str = camera.name
        self.width: int = camera.width
        self.height: int = camera.height

    @property
    def K(self) -> F64:
        return np.asarray(self._camera.K, dtype=float)

    @property
    def T_world_camera(self) -> F64:
        return np.asarray(self._camera.T_world_camera, dtype=float)

    def rgb(self) -> NDArray[np.uint8]:
        self._before()
        return np.asarray(self._camera.rgb())

    def depth(self) -> NDArray[np.float32]:
        self._before()
        return np.asarray(self._camera.depth())

    def rgbd(self) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        self._before()
        rgb, depth = self._camera.rgbd()
        return rgb, depth

    def close(self) -> None:
        self._camera.close()


def model_with_proxies_hidden(world: World, prefix: str = "p_") -> mujoco.MjModel:
    """A copy of the world's model with every geom of a ``{prefix}*`` body made transparent (episode files:
    a replay from ``qpos`` cannot pose mocap proxies, so a viewer draws them from recorded segments)."""
    model = copy.deepcopy(world.model)
    for g in range(model.ngeom):
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.geom_bodyid[g])) or ""
        if body.startswith(prefix):
            model.geom_rgba[g, 3] = 0.0
    return model


def joint_positions(world: World) -> F64:
    """A copy of the world's generalised positions ``qpos`` (nq,)."""
    return np.array(world.data.qpos, dtype=float)

"""The MuJoCo world: composition of robots, people, props and cameras; deterministic stepping.

A :class:`SceneBuilder` collects parts and compiles one ``MjModel``; :class:`World` owns the model and
data, steps them with a fixed timestep, and hands out :class:`SimArm` and
:class:`~dressbot.sim.camera.SimCamera` objects. Same seed and same commands give the same trajectory,
bit for bit (MuJoCo is deterministic on one thread; every noise source draws from a named
``substream`` of the world seed).

Arms are driven as Baxter and the WAM are in velocity mode: a velocity command is integrated into the
target of stiff joint position servos (gravity compensated), held until the next command. Garment
models registered with :meth:`World.add_garment` push on the grippers after every step (a fixed force
can also be given with :meth:`SimArm.set_external_force`, for tests and demos); forces are applied as joint
torques ``J^T F`` every step. People and props collide with the robot (``dressbot.core.collision``); the
wrench estimate is formed from the simulated joint torques, as Baxter's (:meth:`SimArm.external_joint_torques`),
so garment forces and every contact appear in it, and the safety monitor learns the body region of a
person the arm touches.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.control.safety import SafetyConfig, SafetyMonitor
from dressbot.control.wrench import WrenchEstimator, WrenchEstimatorConfig
from dressbot.core.checks import check_array
from dressbot.core.collision import PERSON_CONTYPE
from dressbot.core.errors import ConfigError, InputError
from dressbot.core.geometry import vector_norm
from dressbot.core.rng import substream
from dressbot.core.transforms import matrix_from_quat, quat_from_matrix, rot_z
from dressbot.humans.body_regions import region_of_part
from dressbot.robots import get_robot
from dressbot.robots.description import ArmDescription, RobotDescription
from dressbot.robots.model import address_index
from dressbot.sim.camera import R_MJCAM_OPTICAL, CameraSpec, SimCamera
from dressbot.sim.interfaces import GarmentCoupling, GraspStatus, GripperState, JointLimits, JointState, Pose
from dressbot.sim.render import configure_gl, make_renderer

log = logging.getLogger(__name__)
#: np.clip's ufunc, called directly (np.clip reaches it for float arrays through two Python wrappers)
_clip: Any = np._core.umath.clip  # type: ignore[attr-defined]
F64 = NDArray[np.float64]
#: functions called with every new World (see :func:`observe_worlds`)
_WORLD_OBSERVERS: list[Callable[[World], None]] = []


@contextmanager
def observe_worlds(fn: Callable[[World], None]) -> Iterator[None]:
    """Call ``fn(world)`` with every :class:`World` created inside the ``with`` block (in this thread of
    this process), e.g. to attach a scene recorder (``world.add_step_callback``) to a trial's world that
    the trial builds itself."""
    _WORLD_OBSERVERS.append(fn)
    try:
        yield
    finally:
        _WORLD_OBSERVERS.remove(fn)


def _quiet_attach(parent: mujoco.MjSpec, child: mujoco.MjSpec, frame: Any) -> None:
    """Attach ``child`` without a name prefix (dressbot keeps names unique by construction)."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: None if "empty prefix" in msg else log.warning("mujoco: %s", msg))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            parent.attach(child, frame=frame, prefix="")
    finally:
        mujoco.set_mju_user_warning(previous)


@dataclass(frozen=True)
class _RobotEntry:
    description: RobotDescription
    pos: tuple[float, float, float]
    yaw_rad: float


class SceneBuilder:
    """Collects robots, bodies, cameras and options, then compiles a :class:`World`.

    Args:
        timestep_s: physics timestep [s] (default 2 ms).
        floor: add a ground plane at z = 0.
        offscreen_size: maximum render size (width, height) [px].
    """

    def __init__(self, timestep_s: float = 0.002, floor: bool = True,
                 offscreen_size: tuple[int, int] = (1280, 960)) -> None:
        if not timestep_s > 0:
            raise InputError(f"timestep_s: expected > 0, got {timestep_s}")
        self.timestep_s = timestep_s
        self._robots: list[_RobotEntry] = []
        self._bodies: list[str] = []
        self._graspable: list[str] = []
        self._grasp_sites: dict[str, str | None] = {}
        self._cameras: list[CameraSpec] = []
        self._floor = floor
        self._offscreen = offscreen_size
        self.safety = SafetyConfig()
        self.wrench = WrenchEstimatorConfig()

    def add_robot(self, name: str, pos: ArrayLike = (0.0, 0.0, 0.0), yaw_rad: float = 0.0) -> SceneBuilder:
        """Add robot ``name`` (``baxter``/``wam``) with its base at ``pos`` [m], rotated by ``yaw_rad``."""
        p = check_array(pos, "pos", shape=(3,))
        self._robots.append(_RobotEntry(get_robot(name), (float(p[0]), float(p[1]), float(p[2])), float(yaw_rad)))
        return self

    def add_body_xml(self, xml: str) -> SceneBuilder:
        """Add MJCF text: one or more ``<body>`` elements, or a whole ``<mujoco>`` document.

        Bodies go under the world body; a whole document may bring its own assets, defaults, tendons,
        equalities and actuators.
        """
        self._bodies.append(xml)
        return self

    def add_graspable(self, body: str, site: str | None = None) -> SceneBuilder:
        """Declare a free body (e.g. a shoe) that grippers can pick up: closing a gripper within reach of
        it (of its ``site``, e.g. a handle, if given; else of the body origin) welds it to the gripper."""
        self._graspable.append(body)
        self._grasp_sites[body] = site
        return self

    def add_camera(self, spec: CameraSpec) -> SceneBuilder:
        """Add a camera (world-fixed, or on ``spec.site``)."""
        if any(c.name == spec.name for c in self._cameras):
            raise ConfigError(f"camera {spec.name!r} added twice")
        self._cameras.append(spec)
        return self

    def build(self, seed: int = 0) -> World:
        """Compile the scene and return a :class:`World` seeded with ``seed``."""
        spec = mujoco.MjSpec()
        spec.compiler.degree = False
        spec.option.timestep = self.timestep_s
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.visual.quality.shadowsize = 0
        spec.visual.global_.offwidth = self._offscreen[0]
        spec.visual.global_.offheight = self._offscreen[1]
        spec.stat.extent = 2.0
        spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
        spec.visual.headlight.diffuse = [0.25, 0.25, 0.25]
        spec.visual.headlight.specular = [0.0, 0.0, 0.0]
        spec.worldbody.add_light(pos=[0.0, 0.0, 4.0], dir=[0.0, 0.0, -1.0], diffuse=[0.35, 0.35, 0.35],
                                 specular=[0.1, 0.1, 0.1], castshadow=False)
        spec.worldbody.add_light(pos=[2.0, 2.0, 3.0], dir=[-0.5, -0.5, -1.0], diffuse=[0.2, 0.2, 0.2],
                                 specular=[0.0, 0.0, 0.0], castshadow=False)
        if self._floor:
            spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5.0, 5.0, 0.1],
                                    rgba=[0.82, 0.82, 0.8, 1.0], contype=1, conaffinity=1)
        for entry in self._robots:
            child = mujoco.MjSpec.from_string(entry.description.mjcf())
            quat = quat_from_matrix(rot_z(entry.yaw_rad))
            frame = spec.worldbody.add_frame(pos=list(entry.pos), quat=list(quat))
            _quiet_attach(spec, child, frame)
        for i, xml in enumerate(self._bodies):
            text = xml if xml.lstrip().startswith("<mujoco") else (
                f'<mujoco model="part{i}"><compiler angle="radian" autolimits="true"/>'
                f"<worldbody>{xml}</worldbody></mujoco>")
            try:
                child = mujoco.MjSpec.from_string(text)
            except Exception as exc:
                raise ConfigError(f"body xml #{i}: not valid MJCF ({exc})") from None
            _quiet_attach(spec, child, spec.worldbody.add_frame())
        for body in self._graspable:
            if spec.body(body) is None:
                raise ConfigError(f"graspable body {body!r} is not in the scene")
            for entry in self._robots:
                for arm in entry.description.arms.values():
                    spec.add_equality(name=f"grasp/{arm.name}/{body}", type=mujoco.mjtEq.mjEQ_WELD,
                                      name1=arm.grasp_body, name2=body, objtype=mujoco.mjtObj.mjOBJ_BODY,
                                      active=False)
        for cam in self._cameras:
            R = np.asarray(cam.R_parent_optical, dtype=float) @ R_MJCAM_OPTICAL.T
            cam_quat = list(quat_from_matrix(R))
            if cam.site is None:
                spec.worldbody.add_camera(name=cam.name, pos=list(cam.pos), quat=cam_quat, fovy=cam.fovy_deg)
            else:
                site = spec.site(cam.site)
                if site is None:
                    raise ConfigError(f"camera {cam.name!r}: no site {cam.site!r} to mount it on")
                body = site.parent
                # camera pose in the site's body: site pose composed with the camera offset
                R_body_site = matrix_from_quat(site.quat)
                p = np.asarray(site.pos) + R_body_site @ np.asarray(cam.pos)
                body.add_camera(name=cam.name, pos=list(p), quat=list(quat_from_matrix(R_body_site @ R)),
                                fovy=cam.fovy_deg)
        try:
            previous = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(lambda msg: None if "empty prefix" in msg else log.warning("%s", msg))
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    model = spec.compile()
            finally:
                mujoco.set_mju_user_warning(previous)
        except Exception as exc:
            raise ConfigError(f"scene does not compile: {exc}") from None
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(lambda msg: None)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                xml = spec.to_xml()
        except Exception:  # exporting is best-effort; the compiled model is what runs
            xml = ""
        finally:
            mujoco.set_mju_user_warning(previous)
        world = World(model, self, seed)
        world._mjcf = xml
        return world


class World:
    """A compiled MuJoCo world (create with :meth:`SceneBuilder.build`)."""

    def __init__(self, model: mujoco.MjModel, builder: SceneBuilder, seed: int) -> None:
        configure_gl()
        self.model = model
        self.data = mujoco.MjData(model)
        self.seed = seed
        self.timestep_s = float(model.opt.timestep)
        self._renderers: dict[tuple[int, int], Any] = {}
        self._mjcf = ""
        #: incremented whenever the kinematic state changes (caches such as Jacobians key on it)
        self.state_version = 0
        self._scene_option = mujoco.MjvOption()
        self._step_callbacks: list[Callable[[World], None]] = []
        self._garments: list[GarmentCoupling] = []
        self._graspable = list(builder._graspable)
        self._grasp_sites = dict(builder._grasp_sites)
        self._kinematic: dict[int, float] = {}  # qpos address -> value held by set_joint_positions
        self._kinematic_dofs: list[int] = []  # their dof addresses (held at zero velocity)
        self._kinematic_dof_set: set[int] = set()
        self._kinematic_dof_index = np.zeros(0, dtype=np.int64)  # the same, as an index array
        self._kinematic_held: tuple[NDArray[np.int64], F64] | None = None  # (qpos addresses, values)
        self._joint_adr: dict[str, tuple[int, int]] = {}  # joint name -> (qpos, dof) address
        #: geom id -> ISO/TS 15066 body region, for every person geom (collision bit PERSON_CONTYPE)
        self._geom_region: dict[int, str] = {}
        for gid in np.nonzero(model.geom_contype & PERSON_CONTYPE)[0]:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(gid)) or ""
            region = region_of_part(name) if name else None
            if region is None:
                raise ConfigError(f"person geom #{gid} {name!r}: no body region (name it after its part)")
            self._geom_region[int(gid)] = region
        self._person_geoms = bool(self._geom_region)
        self.arms: dict[str, SimArm] = {}
        self.safety_monitors: dict[str, SafetyMonitor] = {}
        for entry in builder._robots:
            desc = entry.description
            arms = {name: a for name, a in desc.arms.items()}
            monitor = SafetyMonitor.for_arms(builder.safety, arms)
            self.safety_monitors[desc.name] = monitor
            for name, a in arms.items():
                if name in self.arms:
                    raise ConfigError(f"two arms named {name!r} in one scene")
                est = WrenchEstimator(builder.wrench.for_robot(desc), substream(seed, f"wrench/{name}"))
                self.arms[name] = SimArm(self, a, monitor, est)
        self.cameras = {c.name: SimCamera(self, c, substream(seed, f"camera/{c.name}")) for c in builder._cameras}
        self.reset()
        for fn in tuple(_WORLD_OBSERVERS):
            fn(self)

    def mjcf(self) -> str:
        """MJCF text of the composed scene (for episode files and inspection; empty if export failed)."""
        return self._mjcf

    # -- state ---------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    def reset(self, seed: int | None = None) -> None:
        """Reset to the model's initial state with every arm at its home configuration.

        With ``seed``, every noise stream (wrench sensors, cameras) restarts as in a world built with that
        seed, so a trial run after others in one process draws the noise of the same trial in a fresh
        world (the runner's rule: a trial depends on its spec only).
        """
        mujoco.mj_resetData(self.model, self.data)
        self.state_version += 1
        if seed is not None:
            self.seed = seed
            for cam_name, cam in self.cameras.items():
                cam.reseed(substream(seed, f"camera/{cam_name}"))
        for arm_name, arm in self.arms.items():
            arm._reset(substream(seed, f"wrench/{arm_name}") if seed is not None else None)
        for adr, val in self._kinematic.items():
            self.data.qpos[adr] = val
        mujoco.mj_forward(self.model, self.data)

    def arm(self, name: str) -> SimArm:
        """The arm called ``name`` (Baxter ``left``/``right``, WAM ``arm``)."""
        if name not in self.arms:
            raise InputError(f"no arm {name!r} in this world; arms: {', '.join(self.arms) or 'none'}")
        return self.arms[name]

    def camera(self, name: str) -> SimCamera:
        """The camera called ``name``."""
        if name not in self.cameras:
            raise InputError(f"no camera {name!r} in this world; cameras: {', '.join(self.cameras) or 'none'}")
        return self.cameras[name]

    def add_step_callback(self, fn: Callable[[World], None]) -> None:
        """Call ``fn(world)`` after every :meth:`step` call (e.g. a garment model updating its forces)."""
        self._step_callbacks.append(fn)

    def add_garment(self, garment: GarmentCoupling) -> None:
        """Register a garment model: advanced after every :meth:`step` with the grippers' states (keyed by
        arm name); the forces it returns act on the grippers during the next step (joint torques
        ``J^T F``), and its :meth:`~GarmentCoupling.holds` is the arms' grasp status for fabric."""
        self._garments.append(garment)
        self._advance_garments(0.0)

    @property
    def garments(self) -> tuple[GarmentCoupling, ...]:
        """The registered garment models."""
        return tuple(self._garments)

    def _advance_garments(self, dt_s: float) -> None:
        if not self._garments:
            return
        states = {name: arm._gripper_state() for name, arm in self.arms.items()}
        total = {name: np.zeros(3) for name in self.arms}
        for g in self._garments:
            for name, f in g.advance(self.time_s, dt_s, states).items():
                total[name] = total[name] + garment_force(f, name)
        for name, arm in self.arms.items():
            arm._flush_samples()  # samples already due saw the previous force
            arm._f_ext = total[name]

    def set_joint_positions(self, positions: Mapping[str, float]) -> None:
        """Pose joints kinematically (people, mannequins): held there while the world steps [rad or m]."""
        qpos, qvel = self.data.qpos, self.data.qvel
        for name, value in positions.items():
            adr, dof = self._joint_addresses(name)
            v = float(value)
            self._kinematic[adr] = v
            self._kinematic_held = None
            qpos[adr] = v
            qvel[dof] = 0.0
            if dof not in self._kinematic_dof_set:
                self._kinematic_dof_set.add(dof)
                self._kinematic_dofs.append(dof)
                self._kinematic_dof_index = np.array(self._kinematic_dofs, dtype=np.int64)
        self._update_kinematics()

    def _joint_addresses(self, name: str) -> tuple[int, int]:
        """(qpos address, dof address) of joint ``name``, looked up once (a kinematic robot mirrors its
        joints into its scene at every control step)."""
        found = self._joint_adr.get(name)
        if found is None:
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise InputError(f"no joint {name!r} in this world")
            found = self._joint_adr[name] = (int(self.model.jnt_qposadr[jid]), int(self.model.jnt_dofadr[jid]))
        return found

    def site_position(self, name: str) -> F64:
        """World position (3,) of site ``name`` [m]."""
        return self.data.site(name).xpos.copy()

    def body_pose(self, name: str) -> Pose:
        """World pose of body ``name``."""
        b = self.data.body(name)
        return Pose(b.xpos.copy(), b.xmat.reshape(3, 3).copy())

    def _mocap_id(self, body: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        mid = int(self.model.body_mocapid[bid]) if bid >= 0 else -1
        if mid < 0:
            raise InputError(f"no mocap body {body!r} in this world (a kinematically driven body, e.g. a "
                             "person's foot, is declared with mocap=\"true\")")
        return mid

    def mocap_pose(self, body: str) -> Pose:
        """The commanded world pose of the mocap (kinematically driven) body ``body``."""
        mid = self._mocap_id(body)
        return Pose(self.data.mocap_pos[mid].copy(), matrix_from_quat(self.data.mocap_quat[mid]))

    def set_mocap_pose(self, body: str, position_m: ArrayLike, rotation: ArrayLike | None = None) -> None:
        """Drive the mocap body ``body`` (e.g. a person's foot) to a world pose: position (3,) [m] and
        rotation matrix (3, 3) (None: keep its orientation). It moves there at the next step, pushing
        whatever it meets (MuJoCo mocap bodies are not moved by contact forces)."""
        mid = self._mocap_id(body)
        self.data.mocap_pos[mid] = check_array(position_m, "mocap position", shape=(3,))
        if rotation is not None:
            self.data.mocap_quat[mid] = quat_from_matrix(check_array(rotation, "mocap rotation", shape=(3, 3)))

    def _update_kinematics(self) -> None:
        """Positions of bodies, sites, centres of mass and cameras/lights from ``qpos`` (after a step or a
        kinematic posing); invalidates cached Jacobians. Cameras on moving bodies need ``mj_camlight``."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        self.state_version += 1

    # -- stepping ------------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps with the current commands and external forces."""
        if n < 1:
            return
        d = self.data
        horizon = n * self.timestep_s
        d.qfrc_applied[:] = 0.0
        for arm in self.arms.values():
            arm._apply(horizon)
        mujoco.mj_step(self.model, d, nstep=n)
        if self._kinematic:
            if self._kinematic_held is None:  # the posed values as index and value arrays, after a change
                self._kinematic_held = (np.fromiter(self._kinematic.keys(), dtype=np.int64, count=len(self._kinematic)),
                                        np.fromiter(self._kinematic.values(), dtype=np.float64,
                                                    count=len(self._kinematic)))
            d.qpos[self._kinematic_held[0]] = self._kinematic_held[1]
            d.qvel[self._kinematic_dof_index] = 0.0  # a posed person is held: contact does not set it moving
        self._update_kinematics()
        for arm in self.arms.values():
            arm._sense()
        self._advance_garments(horizon)
        for fn in self._step_callbacks:
            fn(self)

    def step_for(self, duration_s: float, control_period_s: float | None = None) -> None:
        """Advance by ``duration_s`` [s], in chunks of ``control_period_s`` (default: all at once)."""
        steps = max(1, int(round(duration_s / self.timestep_s)))
        chunk = steps if control_period_s is None else max(1, int(round(control_period_s / self.timestep_s)))
        while steps > 0:
            k = min(chunk, steps)
            self.step(k)
            steps -= k

    # -- rendering -----------------------------------------------------------------------------------
    def _renderer(self, height: int, width: int) -> Any:
        key = (height, width)
        if key not in self._renderers:
            self._renderers[key] = make_renderer(self.model, height, width)
        return self._renderers[key]

    @staticmethod
    def _no_shadows(renderer: Any) -> None:
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0

    def render_free(self, lookat: ArrayLike, distance_m: float = 2.5, azimuth_deg: float = 150.0,
                    elevation_deg: float = -25.0, width: int = 640, height: int = 480) -> NDArray[np.uint8]:
        """An RGB image (H, W, 3) from a free orbit camera, for figures and contact sheets."""
        r = self._renderer(height, width)
        cam = mujoco.MjvCamera()
        cam.lookat[:] = np.asarray(lookat, dtype=float)
        cam.distance = distance_m
        cam.azimuth = azimuth_deg
        cam.elevation = elevation_deg
        r.disable_depth_rendering()
        r.update_scene(self.data, camera=cam, scene_option=self._scene_option)
        self._no_shadows(r)
        return np.asarray(r.render(), dtype=np.uint8).copy()

    def close(self) -> None:
        """Release renderers (GL contexts), the cameras' included."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        for cam in self.cameras.values():
            cam.close()


class SimArm:
    """A simulated arm implementing :class:`~dressbot.sim.interfaces.ArmInterface`."""

    def __init__(self, world: World, desc: ArmDescription, monitor: SafetyMonitor,
                 estimator: WrenchEstimator) -> None:
        m = world.model
        self.world = world
        self.description = desc
        self.name = desc.name
        self.joint_names = desc.joint_names
        self.safety = monitor
        self.estimator = estimator
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in desc.joint_names]
        self._qadr = address_index([int(m.jnt_qposadr[j]) for j in jids])
        self._dadr = address_index([int(m.jnt_dofadr[j]) for j in jids])
        self._act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, j) for j in desc.joint_names])
        self._grip_act = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, desc.gripper_actuator)
        self._tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, desc.tip_site)
        self._hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, desc.hand_site)
        self._tip_body = int(m.site_bodyid[self._tip])
        root = int(m.jnt_bodyid[jids[0]])
        self._bodies = np.array([b for b in range(m.nbody) if self._descends(m, b, root)], dtype=int)
        #: per geom of the model: whether it belongs to this arm (one of ``_bodies``)
        self._own_geom = np.isin(m.geom_bodyid, self._bodies)
        self._Mqdd = np.zeros(m.nv)
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self._J = np.zeros((6, len(desc.joint_names)))
        self._jac_version = -1
        self._jac_q = b""
        self._contacts: tuple[tuple[int, str], ...] = ()
        self._contacts_version = -1
        self.lower_rad = np.array([j.lower_rad for j in desc.joints])
        self.upper_rad = np.array([j.upper_rad for j in desc.joints])
        self.velocity_limit_rad_s = np.array([j.velocity_limit_rad_s for j in desc.joints])
        self.limits = JointLimits(self.lower_rad.copy(), self.upper_rad.copy(), self.velocity_limit_rad_s.copy())
        #: hold position when no command arrived for this long [s] (None: hold the last command forever);
        #: :class:`~dressbot.sim.robot.MujocoRobot` sets the real robot's value
        self.command_timeout_s: float | None = None
        self._cmd_time_s = 0.0
        self._gripper_closed = False
        #: radius around the grasp point in which a declared graspable body is welded on closing [m]
        self.grasp_radius_m = 0.05
        self._q_target = np.zeros(len(jids))
        self._qd_cmd = np.zeros(len(jids))
        self._f_ext = np.zeros(3)
        self._pending_samples = 0
        self._sensor_period_s = 1.0 / estimator.config.rate_hz
        self._last_sample_tick = 0
        self.grasped: str | None = None

    @staticmethod
    def _descends(m: mujoco.MjModel, body: int, root: int) -> bool:
        while body > 0:
            if body == root:
                return True
            body = int(m.body_parentid[body])
        return False

    def _reset(self, noise_rng: np.random.Generator | None = None) -> None:
        d = self.world.data
        home = np.asarray(self.description.home_rad, dtype=float)
        d.qpos[self._qadr] = home
        d.ctrl[self._act] = home
        self._q_target = home.copy()
        self._qd_cmd[:] = 0.0
        self._cmd_time_s = 0.0
        self._f_ext[:] = 0.0
        self._pending_samples = 0
        self._last_sample_tick = 0
        self.estimator.reset(noise_rng)
        self.open_gripper()

    # -- state ---------------------------------------------------------------------------------------
    def q(self) -> F64:
        return self.world.data.qpos[self._qadr].copy()

    def qd(self) -> F64:
        return self.world.data.qvel[self._dadr].copy()

    def joint_state(self) -> JointState:
        """The joint state stamped with the simulated time (never stale in the simulator)."""
        d = self.world.data
        return JointState(float(d.time), d.qpos[self._qadr].copy(), d.qvel[self._dadr].copy())

    def set_q(self, q_rad: ArrayLike) -> None:
        """Teleport the arm to ``q_rad`` (7,) [rad] with zero velocity (scenario set-up, not control)."""
        q = check_array(q_rad, "q_rad", shape=(len(self.joint_names),))
        d = self.world.data
        d.qpos[self._qadr] = q
        d.qvel[self._dadr] = 0.0
        d.ctrl[self._act] = q
        self._q_target = q.copy()
        self._qd_cmd[:] = 0.0
        self.world._update_kinematics()

    def tip_pose(self) -> Pose:
        d = self.world.data
        return Pose(d.site_xpos[self._tip].copy(), d.site_xmat[self._tip].reshape(3, 3).copy())

    def hand_pose(self) -> Pose:
        d = self.world.data
        return Pose(d.site_xpos[self._hand].copy(), d.site_xmat[self._hand].reshape(3, 3).copy())

    def jacobian(self) -> F64:
        """Geometric Jacobian (6, n) at the grasp point, rows [linear; angular], world frame (read-only).

        Computed once per kinematic state and cached (controllers, the garment force and the wrench
        estimate all use it within one control step).
        """
        # the joint values' bytes: equal bytes are equal values (a -0.0 or NaN difference only recomputes
        # the same Jacobian), at a fraction of np.array_equal's cost (this runs several times per step)
        q = self.world.data.qpos[self._qadr].tobytes()
        if self._jac_version == self.world.state_version and q == self._jac_q:
            return self._J
        mujoco.mj_jacSite(self.world.model, self.world.data, self._jacp, self._jacr, self._tip)
        J = np.empty((6, len(self.joint_names)))
        J[:3] = self._jacp[:, self._dadr]
        J[3:] = self._jacr[:, self._dadr]
        J.flags.writeable = False
        self._J = J
        self._jac_version = self.world.state_version
        self._jac_q = q
        return J

    # -- commands ------------------------------------------------------------------------------------
    def command_joint_velocities(self, qd_rad_s: ArrayLike) -> F64:
        """Command joint velocities (7,) [rad/s] through the safety monitor; returns what was applied.

        Raises:
            SafetyStop: the monitor tripped (force limit, workspace, user stop); the arm holds position.
        """
        qd = np.asarray(qd_rad_s, dtype=float)
        if qd.shape != self._qd_cmd.shape:
            raise InputError(f"qd_rad_s: expected shape {self._qd_cmd.shape}, got {qd.shape}")
        d = self.world.data
        self._flush_samples()
        try:
            safe = self.safety.filter(self.name, float(d.time), d.qpos[self._qadr], qd, d.site_xpos[self._tip],
                                      self.estimator.wrench[:3], self.person_contact_regions())
        except Exception:
            self.hold()
            raise
        self._qd_cmd = safe
        self._cmd_time_s = float(d.time)
        return safe

    def hold(self) -> None:
        """Stop and hold the current position."""
        self._qd_cmd[:] = 0.0
        self._q_target = self.q()

    def halt(self) -> None:
        """Robot protocol: zero the command and hold the current position."""
        self.hold()

    def set_external_force(self, force_world_n: ArrayLike) -> None:
        """Force (3,) [N] the environment (garment) applies at the grasp point, held until changed."""
        self._flush_samples()  # samples already due saw the previous force
        self._f_ext = check_array(force_world_n, "force_world_n", shape=(3,))

    @property
    def external_force(self) -> F64:
        """The true external force (3,) [N] currently applied at the grasp point."""
        return self._f_ext.copy()

    def estimated_wrench(self) -> F64:
        """Filtered wrench estimate (6,) [N, N m] at the grasp point (world frame)."""
        self._flush_samples()
        return self.estimator.wrench.copy()

    def open_gripper(self) -> None:
        """Open the gripper; a welded (grasped) body is let go."""
        self.world.data.ctrl[self._grip_act] = self.world.model.actuator_ctrlrange[self._grip_act, 1]
        self._gripper_closed = False
        if self.grasped is not None:
            eq = mujoco.mj_name2id(self.world.model, mujoco.mjtObj.mjOBJ_EQUALITY, f"grasp/{self.name}/{self.grasped}")
            if eq >= 0:
                self.world.data.eq_active[eq] = 0
        self.grasped = None

    def close_gripper(self) -> None:
        """Close the gripper. A declared graspable body (:meth:`SceneBuilder.add_graspable`) whose origin
        is within :attr:`grasp_radius_m` of the grasp point is held (welded in its relative pose); fabric
        is held when a registered garment model says so."""
        self.world.data.ctrl[self._grip_act] = self.world.model.actuator_ctrlrange[self._grip_act, 0]
        self._gripper_closed = True
        if self.grasped is None:
            near = self._nearest_graspable()
            if near is not None:
                self.grasp(near, max_distance_m=float("inf"))  # in reach of its grasp site

    def _nearest_graspable(self) -> str | None:
        m, d = self.world.model, self.world.data
        tip = d.site_xpos[self._tip]
        best, dist = None, self.grasp_radius_m
        for body in self.world._graspable:
            site = self.world._grasp_sites.get(body)
            if site is not None:
                at = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)]
            else:
                at = d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)]
            r = float(np.linalg.norm(at - tip))
            if r <= dist:
                best, dist = body, r
        return best

    def grasp_status(self) -> GraspStatus:
        """Robot protocol: open, closed on nothing, or holding a welded body or fabric."""
        if not self._gripper_closed:
            return GraspStatus.OPEN
        if self.grasped is not None and self.grasped in self.world._graspable:
            return GraspStatus.HOLDING
        if any(g.holds(self.name) for g in self.world._garments):
            return GraspStatus.HOLDING
        return GraspStatus.CLOSED_EMPTY

    def _gripper_state(self) -> GripperState:
        pose = self.tip_pose()
        v = self.jacobian()[:3] @ self.world.data.qvel[self._dadr]
        return GripperState(pose.p, pose.R, v, self._gripper_closed)

    def grasp(self, name: str, max_distance_m: float = 0.05) -> None:
        """Close the gripper on ``name``.

        For a body declared with :meth:`SceneBuilder.add_graspable`, the body is welded to the gripper in
        its current relative pose if it is within ``max_distance_m`` of the grasp point; otherwise ``name``
        is a garment point that the garment model attaches to this gripper (it reads ``grasped``).

        Raises:
            InputError: the graspable body is out of reach of the open gripper.
        """
        m, d = self.world.model, self.world.data
        eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"grasp/{self.name}/{name}")
        if eq >= 0:
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            gid = int(m.eq_obj1id[eq])
            dist = float(np.linalg.norm(d.xpos[bid] - d.site_xpos[self._tip]))
            if dist > max_distance_m:
                raise InputError(f"grasp: {name!r} is {dist:.3f} m from the {self.name} gripper "
                                 f"(at most {max_distance_m:.3f} m)")
            # weld in the current relative pose: relpose = pose of body 2 in body 1
            R1 = d.xmat[gid].reshape(3, 3)
            rel_p = R1.T @ (d.xpos[bid] - d.xpos[gid])
            rel_q = quat_from_matrix(R1.T @ d.xmat[bid].reshape(3, 3))
            m.eq_data[eq, 0:3] = 0.0
            m.eq_data[eq, 3:6] = rel_p
            m.eq_data[eq, 6:10] = rel_q
            d.eq_active[eq] = 1
        self.world.data.ctrl[self._grip_act] = m.actuator_ctrlrange[self._grip_act, 0]
        self._gripper_closed = True
        self.grasped = name

    def release(self) -> None:
        self.open_gripper()

    # -- called by World.step ------------------------------------------------------------------------
    def _apply(self, horizon_s: float) -> None:
        d = self.world.data
        # any(tolist()): ndarray.any()'s truth (a non-zero or NaN entry) without numpy's reduction set-up
        if self.command_timeout_s is not None and any(self._qd_cmd.tolist()) \
                and float(d.time) - self._cmd_time_s >= self.command_timeout_s - 1e-9:
            self.hold()  # no command within the timeout: the arm holds, as Baxter and the WAM do
        q_next = self._q_target + self._qd_cmd * horizon_s
        # the servo target stays inside the safety monitor's soft range (its position margin, the one
        # definition): the monitor stops motion on the measured q at that margin, but the target leads the
        # measured q by the servo lag (30 mrad at 0.5 rad/s), so a target clipped only at the hard range
        # drove the joint onto its hard stop, whose constraint torque the wrench estimate reads as external
        # (Baxter's e1 at -0.052 rad: 3.2 N m, 23 N at the grasp); a real arm held at its soft limit never
        # loads its hard stop
        lo, hi = soft_range(self, self.lower_rad, self.upper_rad, self.safety.config.position_margin_rad)
        _clip(q_next, lo, hi, out=q_next)
        self._q_target = q_next
        d.ctrl[self._act] = q_next
        if any(self._f_ext.tolist()):
            J = self.jacobian()
            d.qfrc_applied[self._dadr] += J[:3].T @ self._f_ext

    def _sense(self) -> None:
        # count the sensor samples (at the estimator's rate) that fell due during this step call; they are
        # computed when the estimate is next read, at the current configuration (sample-and-hold)
        tick = int(self.world.data.time / self._sensor_period_s + 1e-9)
        self._pending_samples += max(0, tick - self._last_sample_tick)
        self._last_sample_tick = tick

    def _flush_samples(self) -> None:
        if self._pending_samples <= 0:
            return
        n = min(self._pending_samples, self.estimator.config.median_window)
        self._pending_samples = 0
        J = self.jacobian()
        self.estimator.update(J, self.external_joint_torques(), n_samples=n)

    def external_joint_torques(self) -> F64:
        """External joint torques (n,) [N m] the wrench estimator senses, as Baxter forms them.

        The joint torques the arm produced (servo and gravity-compensation torques, ``qfrc_actuator`` and
        ``qfrc_passive``) are subtracted from the torques its model predicts for the motion that happened
        (``M(q) qdd + c(q, qd)``, gravity included); what remains is what the world applied from outside:
        garment forces, contact with people, props and the world, grasped payloads (through their welds),
        and the arm's joint limits. Then the configured model error (friction, gravity model, payload).
        All terms are those of the last physics step (MuJoCo keeps them consistent until the next one).
        """
        m, d = self.world.model, self.world.data
        Mqdd = self._Mqdd
        mujoco.mj_mulM(m, d, Mqdd, d.qacc)
        i = self._dadr
        tau = Mqdd[i] + d.qfrc_bias[i] - d.qfrc_actuator[i] - d.qfrc_passive[i]
        c = self.estimator.config
        return tau + c.model_error_nm(self.jacobian(), d.qvel[i], d.qfrc_gravcomp[i])

    def person_contact_force_n(self) -> float:
        """Sum of the contact force magnitudes [N] between this arm (links, gripper) and the people now
        (MuJoCo's contact forces of the last step; truth for evaluation, not a sensor)."""
        contacts = self._person_contacts()
        if not contacts:
            return 0.0
        d = self.world.data
        f6 = np.zeros(6)
        total = 0.0
        for k, _ in contacts:
            mujoco.mj_contactForce(self.world.model, d, k, f6)
            total += vector_norm(f6[:3])
        return total

    def _person_contacts(self) -> tuple[tuple[int, str], ...]:
        """(contact index, body region) of each contact between this arm and a person now, in MuJoCo's
        contact order; found once per physics state (contacts change only when the world steps or resets,
        and both advance ``World.state_version``), then reused by the safety monitor's command filter and
        the contact-force read-out of the same control step."""
        world = self.world
        if self._contacts_version == world.state_version:
            return self._contacts
        d = world.data
        n = int(d.ncon)
        out: tuple[tuple[int, str], ...] = ()
        if n and world._person_geoms:
            g = d.contact.geom[:n]
            mine = self._own_geom[g]  # (n, 2): which side of each contact is this arm (np.isin's answer)
            if mine.any():
                regions = world._geom_region
                out = tuple((int(k), regions[int(g[k, 1 - s])]) for k, s in zip(*np.nonzero(mine), strict=True)
                            if int(g[k, 1 - s]) in regions)
        self._contacts, self._contacts_version = out, world.state_version
        return out

    def person_contact_regions(self) -> tuple[str, ...]:
        """ISO/TS 15066 body regions of the people this arm (any of its links or its gripper) touches now."""
        contacts = self._person_contacts()
        return tuple(sorted({region for _, region in contacts})) if contacts else ()

def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> F64:
    """Rotation (3, 3) of an optical frame (z forward, x right, y down) at ``eye`` looking at ``target``."""
    e = np.asarray(eye, dtype=float)
    z = np.asarray(target, dtype=float) - e
    z /= np.linalg.norm(z)
    u = np.asarray(up, dtype=float)
    x = np.cross(z, u)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def rotation_tuple(R: ArrayLike) -> tuple[tuple[float, float, float], ...]:
    """A rotation matrix as nested tuples (for frozen CameraSpec fields)."""
    M = np.asarray(R, dtype=float)
    return tuple((float(r[0]), float(r[1]), float(r[2])) for r in M)






def soft_range(owner: Any, lower_rad: F64, upper_rad: F64, margin_rad: float) -> tuple[F64, F64]:
    """``(lower_rad + margin_rad, upper_rad - margin_rad)``: an arm's soft joint range inside the safety
    monitor's position margin, formed once per margin value and kept on ``owner`` (the arm; read-only
    arrays; the limits of an arm do not change)."""
    cached = owner.__dict__.get("_soft_range")
    if cached is not None and cached[0] == margin_rad:
        return cached[1], cached[2]
    lo = lower_rad + margin_rad
    hi = upper_rad - margin_rad
    lo.flags.writeable = hi.flags.writeable = False
    owner.__dict__["_soft_range"] = (margin_rad, lo, hi)
    return lo, hi


def garment_force(f: Any, arm: str) -> F64:
    """A garment model's force on gripper ``arm`` as a finite float64 (3,) [N]: ``check_array(f, ...,
    shape=(3,))``, with its checks done in Python for the usual float64 (3,) array (the per-step case)."""
    if type(f) is np.ndarray and f.dtype == np.float64 and f.shape == (3,):
        x, y, z = f.tolist()
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(z):
            return f
    return check_array(f, f"garment force on {arm}", shape=(3,))

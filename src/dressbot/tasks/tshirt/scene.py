"""The T-shirt scene and the robot backends a trial runs on.

The scene is Baxter (base 0.93 m above the floor), the :class:`dressbot.humans.Mannequin` at the scenario's
placement (see :class:`~dressbot.tasks.tshirt.mannequin.MannequinParams`) and a Kinect v2-like depth camera
(512 x 424, ~60 deg vertical field of view) at the pose of :class:`~dressbot.tasks.tshirt.kinect.KinectParams`,
composed with the public :class:`dressbot.sim.SceneBuilder`.

:func:`open_setup` gives what a trial talks to — a :class:`~dressbot.sim.interfaces.Robot` and the Kinect as a
:class:`~dressbot.sim.interfaces.CameraInterface` — for either backend:

* ``"sim"``: :class:`dressbot.sim.MujocoRobot` over the scene (arm dynamics, position servos in velocity mode);
* ``"kinematic"``: :class:`dressbot.sim.KinematicRobot` (ideal joint integration, the same Baxter kinematic
  model and wrench sensor model), with the scene as its rendering ``scene`` so the camera sees the same
  mannequin and the arms where the kinematic robot has them.

A real-robot backend would give the same pair from the ROS adapter and the Kinect driver.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

from numpy.typing import ArrayLike

from dressbot.core.checks import check_choice

if TYPE_CHECKING:
    from dressbot.control.wrench import WrenchEstimatorConfig
    from dressbot.sim import World
    from dressbot.sim.interfaces import CameraInterface, Robot
    from dressbot.tasks.tshirt.system import TShirtScenario

#: name of the Kinect v2-like camera in the scene
CAMERA = "kinect2"
#: physics timestep of the MuJoCo world [s]; the control rate (``TShirtScenario.rate_hz``) sets the sub-steps
TIMESTEP_S = 0.002
#: robot backends of ``--robot``
BACKENDS = ("sim", "kinematic")
#: the calibration marker: a ball the gripper holds (seed 001 §3.2 "points observed by Baxter and Kinect"),
#: painted a saturated green no other object in the scene has (our choice), radius [m]
MARKER_NAME = "calib_marker"
MARKER_RGB = (0, 230, 0)
MARKER_RADIUS_M = 0.02
#: where the hidden marker is parked (robot base frame, below the floor, out of every view) [m]
MARKER_PARK_M = (0.0, 0.0, -5.0)


def build_world(scenario: TShirtScenario, inclination_deg: float, seed: int) -> World:
    """The MuJoCo world of one trial: Baxter + mannequin (scenario placement) + Kinect v2-like camera."""
    from dressbot.humans import Mannequin as HumansMannequin
    from dressbot.sim import CameraSpec, SceneBuilder, rotation_tuple
    from dressbot.sim.proxies import CapsuleProxies, capsule_proxies_xml

    base_z = scenario.mannequin.robot_base_z_m
    mq = HumansMannequin(scenario.mannequin.humans_params(inclination_deg))
    b = SceneBuilder(timestep_s=TIMESTEP_S)
    b.add_robot("baxter", pos=(0.0, 0.0, base_z))
    b.add_body_xml(mq.mjcf())
    b.add_body_xml(capsule_proxies_xml({MARKER_NAME: (*(c / 255.0 for c in MARKER_RGB), 1.0)}, prefix="v_",
                                       radius_m=MARKER_RADIUS_M, half_length_m=CapsuleProxies.MIN_HALF_LENGTH_M))
    kin = scenario.kinect
    T = kin.T_robot_camera()
    fovy = math.degrees(2.0 * math.atan(0.5 * kin.height / kin.fy_px))
    pos = (float(T[0, 3]), float(T[1, 3]), float(T[2, 3] + base_z))
    b.add_camera(CameraSpec(CAMERA, pos, rotation_tuple(T[:3, :3]), fovy, kin.width, kin.height))
    b.wrench = wrench_config(scenario)
    return b.build(seed=seed)


def wrench_config(scenario: TShirtScenario) -> WrenchEstimatorConfig:
    """Baxter's endpoint wrench estimate with seed 001's median filter (both backends)."""
    from dressbot.control.wrench import WrenchEstimatorConfig

    return WrenchEstimatorConfig(median_window=scenario.sensor.median_window)


class CalibrationMarker:
    """The calibration ball in the scene (a mocap proxy drawn by the renderer, no collision).

    Stands in for the marker held by the gripper: :meth:`place` puts it where the gripper would hold it
    (robot base frame), :meth:`hide` parks it out of view. The arm itself is not moved to each point (a
    simplification: ten arm moves per trial), so the arm never occludes the marker.
    """

    radius_m = MARKER_RADIUS_M
    rgb = MARKER_RGB

    def __init__(self, world: World, robot_base_z_m: float) -> None:
        from dressbot.sim.proxies import CapsuleProxies

        self._proxies = CapsuleProxies(world, [MARKER_NAME], prefix="v_")
        self._z = float(robot_base_z_m)
        self.hide()

    def place(self, p_robot_m: ArrayLike) -> None:
        """Put the ball's centre at ``p_robot_m`` (3,) [m], robot base frame (the base is at (0, 0, z))."""
        import numpy as np

        from dressbot.sim.proxies import CapsuleProxies

        p = np.asarray(p_robot_m, dtype=float) + np.array([0.0, 0.0, self._z])
        half = CapsuleProxies.MIN_HALF_LENGTH_M
        self._proxies.place({MARKER_NAME: (p - [0.0, 0.0, half], p + [0.0, 0.0, half], self.radius_m)})

    def hide(self) -> None:
        self.place(MARKER_PARK_M)


class Setup(NamedTuple):
    """What a trial talks to: the robot (protocol), the Kinect (camera protocol) and the calibration marker."""

    robot: Robot
    camera: CameraInterface
    marker: CalibrationMarker | None = None


def open_setup(backend: str, scenario: TShirtScenario, inclination_deg: float, seed: int) -> Setup:
    """Robot and camera of one trial on ``backend`` (``"sim"`` or ``"kinematic"``); close with ``robot.close()``.

    Both backends see the same scene (mannequin at ``inclination_deg``, camera), the same wrench sensor model
    (seed 001's median window) and the same safety limits, and are deterministic by ``seed``.
    """
    from dressbot.sim import KinematicRobot, MujocoRobot

    check_choice(backend, "robot", BACKENDS)
    world = build_world(scenario, inclination_deg, seed)
    dt = 1.0 / scenario.rate_hz
    if backend == "sim":
        robot: Robot = MujocoRobot(world, "baxter", control_period_s=dt)
    else:
        # the scene's default safety limits (SceneBuilder().safety) and the same sensor model
        robot = KinematicRobot("baxter", base_pos=(0.0, 0.0, scenario.mannequin.robot_base_z_m),
                               control_period_s=dt, wrench=wrench_config(scenario), seed=seed, scene=world)
    return Setup(robot, world.camera(CAMERA), CalibrationMarker(world, scenario.mannequin.robot_base_z_m))

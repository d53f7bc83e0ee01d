"""The T-shirt trial on a Baxter it does not own (``--robot ros``; :mod:`dressbot.tasks.remote`).

Who does what (seed 001's testing phase split at the robot protocol):

* **Served simulator** (``dressbot ros serve --robot baxter --camera-rate R``): the trial's scene, built by
  the in-process code (:func:`~dressbot.tasks.tshirt.execution.set_up_scene` on MuJoCo: the mannequin at
  the seed's jittered inclination, the Kinect, the T-shirt handed over to both grippers), the T-shirt's
  mechanics, and the **calibration marker**: the gripper-held ball of seed 001 §3.2 is a proxy of the
  served world, placed and hidden when the client's calibration asks (the scene's ``"marker"`` action).
  The evaluation state is the two armholes' state (topology, depth, sticking, events).
* **This process**: the controller only — the skill learned from the in-process demonstration on
  MuJoCo (:func:`~dressbot.tasks.tshirt.execution.skill_for`), the Kinect calibration and landmarks
  from the served Kinect's image topics (after each marker move it waits for a frame rendered after it),
  the DMP plan, the resolved-rate tracking at 100 Hz over the robot protocol, the force-threshold
  detector on the robot's estimated wrench and the back-off; the record of the true garment force and
  the score read the served evaluation state.
* **Real robot**: refused (one line): nothing would hold the marker for the calibration or score the trial.

Times: in process the world's clock starts with the plan; over ROS the served clock also runs during
set-up, calibration and planning, so the served armhole events are shifted to the plan's time base by
the robot time of the controller's first control step (its first true-force read).
"""

from __future__ import annotations

import json
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from dressbot.core.config import config_from_dict, config_to_dict
from dressbot.core.errors import DressbotError, InputError
from dressbot.core.io import dumps_json
from dressbot.garments.tshirt import Armhole
from dressbot.tasks.remote import RemoteRig, SceneRequest, ServedScene, connect_remote, true_force
from dressbot.tasks.tshirt.mannequin import ARMS
from dressbot.tasks.tshirt.scene import CAMERA, Setup

if TYPE_CHECKING:
    from dressbot.sim.interfaces import Robot
    from dressbot.tasks.tshirt.system import TShirtScenario

#: the scenario's parts the served scene is built from (the controller's own — DMP, teacher, tracking —
#: stay with the client)
SCENE_CONFIGS = ("garment", "sensor", "kinect", "mannequin")
#: camera frames to wait for after a marker move (the first may have been rendered before it)
FRAMES_AFTER_MARKER = 2


def scenario_json(scenario: TShirtScenario) -> dict[str, Any]:
    """The scene part of ``scenario`` (JSON-able): its scalar fields and the scene's configurations."""
    from dataclasses import fields

    out: dict[str, Any] = {f.name: getattr(scenario, f.name) for f in fields(scenario)
                           if isinstance(getattr(scenario, f.name), (int, float, str, type(None)))}
    for name in SCENE_CONFIGS:
        out[name] = json.loads(dumps_json(config_to_dict(getattr(scenario, name)), indent=None))
    return out


def scenario_from_json(d: dict[str, Any]) -> TShirtScenario:
    from dressbot.tasks.tshirt.system import TShirtScenario

    sc = TShirtScenario()
    nested = {name: config_from_dict(type(getattr(sc, name)), d[name], name) for name in SCENE_CONFIGS if name in d}
    return replace(sc, **{k: v for k, v in d.items() if k not in SCENE_CONFIGS}, **nested)


def tshirt_request(scenario: TShirtScenario, seed: int) -> SceneRequest:
    return SceneRequest("tshirt", "baxter", seed, {"scenario": scenario_json(scenario)},
                        base_pos=(0.0, 0.0, scenario.mannequin.robot_base_z_m),
                        control_period_s=1.0 / scenario.rate_hz, cameras=(CAMERA,))


class ServedMarker:
    """The served world's calibration marker (as :class:`~dressbot.tasks.tshirt.scene.CalibrationMarker`):
    each move is the served scene's ``"marker"`` action; then the robot holds until the Kinect has
    published :data:`FRAMES_AFTER_MARKER` camera periods later (a frame rendered after the move)."""

    def __init__(self, rig: RemoteRig, robot: Robot) -> None:
        from dressbot.tasks.tshirt.scene import MARKER_RADIUS_M, MARKER_RGB

        self.rig, self.robot = rig, robot
        self.radius_m, self.rgb = MARKER_RADIUS_M, MARKER_RGB

    def _move(self, p: list[float] | None) -> None:
        ans = self.rig.act("marker", {"p_robot_m": p})
        period = ans.get("camera_period_s")
        if not period:
            raise DressbotError("--robot ros: the served simulator publishes no camera images",
                                hint="start `dressbot ros serve` with --camera-rate > 0")
        t_until = float(ans["t_s"]) + FRAMES_AFTER_MARKER * float(period)
        while self.robot.now() < t_until:
            self.robot.step()

    def place(self, p_robot_m: ArrayLike) -> None:
        self._move([float(v) for v in np.asarray(p_robot_m, dtype=float)])

    def hide(self) -> None:
        self._move(None)


class _ServedArmhole:
    def __init__(self, owner: ServedTShirt, arm: str) -> None:
        self._owner, self._arm = owner, arm

    @property
    def state(self) -> Armhole:
        return self._owner.armhole(self._arm)


class ServedTShirt:
    """The served T-shirt as the trial's evaluation reads a :class:`~dressbot.garments.tshirt.TShirtGarment`
    (``armholes[arm].state``, times on the plan's time base) and the true garment force per control step."""

    def __init__(self, rig: RemoteRig, offset_s: float) -> None:
        self.rig = rig
        self._offset_s = offset_s  # the served world's time 0 on the robot's clock
        self._t_plan0: float | None = None
        self._frozen: dict[str, Any] | None = None
        self.armholes = {arm: _ServedArmhole(self, arm) for arm in ARMS}

    def force_n(self, robot: Robot, arm: str) -> float:
        """|true external force| on ``arm`` [N] at the robot's latest joint state (for the record)."""
        if self._t_plan0 is None:
            self._t_plan0 = robot.now()
        return float(np.linalg.norm(true_force(self.rig, arm)))

    def _state(self) -> dict[str, Any]:
        if self._frozen is not None:
            return self._frozen
        ev = self.rig.evaluation()
        if ev is None:
            raise DressbotError("--robot ros: no served T-shirt state")
        return ev

    def freeze(self) -> None:
        """Keep the evaluation state of now (before the robot disconnects)."""
        self._frozen = self._state()

    def armhole(self, arm: str) -> Armhole:
        d = self._state()["armholes"][arm]
        shift = self._offset_s - (self._t_plan0 if self._t_plan0 is not None else self._offset_s)

        def t(v: float | None) -> float | None:
            return None if v is None else float(v) + shift

        return Armhole(d["state"], float(d["depth_m"]), int(d["segment"]), t(d["event_time_s"]),
                       t(d["stuck_since_s"]), None, [(float(te) + shift, str(w)) for te, w in d["events"]])


def connect_tshirt(scenario: TShirtScenario, seed: int) -> tuple[RemoteRig, Setup, ServedTShirt]:
    """The trial's rig, its set-up (robot, served Kinect, served marker) and the served T-shirt.

    Raises:
        InputError: the master is a real robot (see the module docstring).
    """
    rig = connect_remote(tshirt_request(scenario, seed))
    try:
        if not rig.served:
            raise InputError("tshirt --robot ros: only against the served simulator (`dressbot ros serve`)",
                             hint="the Kinect calibration needs the marker held in view (docs/ros.md)")
        info = rig.scene_info
        setup = Setup(rig.robot, rig.camera(CAMERA), ServedMarker(rig, rig.robot))  # type: ignore[arg-type]
        return rig, setup, ServedTShirt(rig, float(info.get("t_s", 0.0)))
    except BaseException:
        rig.close()
        raise


def armhole_json(a: Armhole) -> dict[str, Any]:
    return {"state": a.state, "depth_m": float(a.depth_m), "segment": int(a.segment),
            "event_time_s": a.event_time_s, "stuck_since_s": a.stuck_since_s,
            "events": [[float(te), str(w)] for te, w in a.events]}


def served_scene(request: SceneRequest) -> ServedScene:
    """The served world of a T-shirt trial request (the server's side)."""
    from dressbot.tasks.tshirt.execution import set_up_scene
    from dressbot.tasks.tshirt.system import TShirtScenario

    s = request.scene
    scenario = scenario_from_json(s["scenario"]) if s.get("scenario") else TShirtScenario()
    _, setup, garment = set_up_scene(scenario, request.seed, "sim")
    marker = setup.marker
    assert marker is not None

    def action(name: str, args: dict[str, Any]) -> dict[str, Any]:
        if name != "marker":
            raise InputError(f"tshirt scene: no action {name!r} (actions: marker)")
        p = args.get("p_robot_m")
        if p is None:
            marker.hide()
        else:
            marker.place(np.asarray(p, dtype=float))
        return {}

    def evaluation() -> dict[str, Any]:
        return {"armholes": {arm: armhole_json(garment.armholes[arm].state) for arm in ARMS}}

    info = {"base_pos": [float(v) for v in setup.robot.base_pose().p], "cameras": [CAMERA]}
    return ServedScene(setup.robot.sim.world, setup.robot, evaluation=evaluation, action=action, info=info)


__all__ = ["ServedMarker", "ServedTShirt", "connect_tshirt", "served_scene", "tshirt_request"]

"""``--robot ros`` of the task commands: :func:`connect_task`, the connector of :mod:`dressbot.tasks.remote`.

It connects this process's node to the master, and

* against ``dressbot ros serve`` (the master has a ``/dressbot/sim/scene`` publisher): asks the server to
  build the task's scene (a JSON request on ``/dressbot/sim/setup``, acknowledged on the latched
  ``/dressbot/sim/scene``), then connects the robot; the served scenario's evaluation state comes on
  ``/dressbot/sim/evaluation`` (``std_msgs/String``, JSON, stamped with the joint states it goes with);
* on a real robot: connects the robot; there is no scene to set up and nothing to evaluate.

The simulator topics carry JSON in ``std_msgs/String`` (standard types only: any ROS tool reads them);
they exist only on the served simulator. A real robot never sees them.
"""

from __future__ import annotations

import json
import threading
import time
import uuid
from dataclasses import asdict
from typing import Any

from dressbot.core.errors import DressbotError, RobotConnectionError
from dressbot.ros.connect import connect, init_node
from dressbot.tasks.remote import SceneRequest

#: the served simulator's set-up topics
SETUP_TOPIC = "/dressbot/sim/setup"
SCENE_TOPIC = "/dressbot/sim/scene"
EVALUATION_TOPIC = "/dressbot/sim/evaluation"
#: longest wait for the server to build a scene [s of wall clock]
SETUP_TIMEOUT_S = 120.0
#: longest wait for the evaluation state of the latest joint state [s of wall clock]
EVALUATION_WAIT_S = 0.5
#: longest wait for the first evaluation state after connecting (a new subscription) [s of wall clock]
FIRST_EVALUATION_WAIT_S = 10.0


def request_json(request: SceneRequest, kind: str = "setup") -> dict[str, Any]:
    """The set-up request as sent (JSON-able)."""
    d = asdict(request)
    d["safety"] = None  # dressbot's limits are the client's; the server applies the robot's own
    d["wrench"] = None
    return {"id": uuid.uuid4().hex, "kind": kind, **d}


def served(master_uri: str) -> bool:
    """Whether ``dressbot ros serve`` is on the master (something publishes :data:`SCENE_TOPIC`)."""
    import rosgraph
    import rospy

    try:
        pubs, _, _ = rosgraph.Master(rospy.get_name(), master_uri=master_uri).getSystemState()
    except Exception as exc:  # noqa: BLE001 - any transport failure is "no master"
        raise RobotConnectionError(f"the ROS master at {master_uri} does not answer ({exc})") from None
    return any(t == SCENE_TOPIC for t, _ in pubs)


class RosTaskRig:
    """A :class:`~dressbot.tasks.remote.RemoteRig` over ROS (see the module docstring)."""

    def __init__(self, request: SceneRequest, master_uri: str) -> None:
        import rospy
        from std_msgs.msg import String

        init_node(master_uri)
        self.master_uri = master_uri
        self.served = served(master_uri)
        self._cond = threading.Condition()
        self._scene: dict[str, Any] | None = None
        self._evaluation: dict[str, Any] | None = None
        self._subs: list[Any] = []
        self._setup_pub: Any = None
        self.robot: Any = None
        self.scene_info: dict[str, Any] = {}
        if self.served:
            self._setup_pub = rospy.Publisher(SETUP_TOPIC, String, queue_size=2, latch=True)
            self._subs.append(rospy.Subscriber(SCENE_TOPIC, String, self._on_scene, queue_size=2))
            self.scene_info = self._ask(request_json(request))
            self._wait_for_clock(float(self.scene_info.get("t_s", 0.0)))
            self._subs.append(rospy.Subscriber(EVALUATION_TOPIC, String, self._on_evaluation, queue_size=2,
                                               tcp_nodelay=True))
        self._request = request
        self.robot = self._connect()

    def _connect(self) -> Any:
        r = self._request
        return connect(r.robot, self.master_uri, base_pos=r.base_pos, base_yaw_rad=r.base_yaw_rad,
                       control_period_s=r.control_period_s, safety=r.safety, wrench=r.wrench)

    # -- the served simulator ----------------------------------------------------------------------------
    def _on_scene(self, msg: Any) -> None:
        with self._cond:
            self._scene = json.loads(msg.data)
            self._cond.notify_all()

    def _on_evaluation(self, msg: Any) -> None:
        with self._cond:
            self._evaluation = json.loads(msg.data)
            self._cond.notify_all()

    def _ask(self, req: dict[str, Any]) -> dict[str, Any]:
        from std_msgs.msg import String

        self._setup_pub.publish(String(data=json.dumps(req)))
        deadline = time.monotonic() + SETUP_TIMEOUT_S
        with self._cond:
            while self._scene is None or self._scene.get("id") != req["id"]:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RobotConnectionError(f"dressbot ros serve did not set up the {req['task']} scene in "
                                               f"{SETUP_TIMEOUT_S:.0f} s", hint="is the server still running?")
                self._cond.wait(min(left, 0.5))
            scene = dict(self._scene)
            if req.get("kind") != "act":  # a new or reset scene: its evaluation state starts anew
                self._evaluation = None
        if not scene.get("ok"):
            raise DressbotError(f"dressbot ros serve refused the {req['task']} scene: {scene.get('error')}")
        return scene

    def _wait_for_clock(self, t_s: float) -> None:
        """Until this node's ROS time reaches the new world's start (its ``/clock`` subscription follows
        the rebuilt server's publisher with a delay of its own)."""
        import rospy

        deadline = time.monotonic() + SETUP_TIMEOUT_S
        while rospy.get_time() < t_s:
            if time.monotonic() > deadline:
                raise RobotConnectionError(f"the served clock never reached the new scene's start ({t_s:.3f} s)",
                                           hint="is the server still running?")
            time.sleep(0.01)

    def evaluation(self) -> dict[str, Any] | None:
        if not self.served:
            return None
        stamp = min(a.joint_state().stamp_s for a in self.robot.arms.values())
        deadline = time.monotonic() + (EVALUATION_WAIT_S if self._evaluation is not None else FIRST_EVALUATION_WAIT_S)
        with self._cond:
            while self._evaluation is None or self._evaluation["t_s"] < stamp - 1e-6:
                left = deadline - time.monotonic()
                if left <= 0:
                    if self._evaluation is None:
                        raise RobotConnectionError("dressbot ros serve publishes no evaluation state",
                                                   hint="is the server still running?")
                    break
                self._cond.wait(left)
            return self._evaluation

    def camera(self, name: str) -> Any:
        from dressbot.ros.camera import RosCamera

        return RosCamera(name)

    def reset(self, request: SceneRequest) -> None:
        """Served: the server sets the scene up again in place (its reset: garment back, arm home);
        the robot stays connected. Real robot: nothing (the operator's)."""
        if self.served:
            self.scene_info = self._ask(request_json(request, kind="reset"))

    def act(self, name: str, args: dict[str, Any] | None = None) -> dict[str, Any]:
        """Served: the server runs the scene's action ``name`` and answers when it is done (on the scene
        topic, like a set-up). Real robot: a DressbotError (nothing simulates the person)."""
        if not self.served:
            raise DressbotError(f"--robot ros: {name!r} needs the served simulator (a real robot simulates no person)")
        answer = self._ask({**request_json(self._request, kind="act"), "action": name, "args": args or {}})
        return {**answer["answer"], "t_s": answer["t_s"], "camera_period_s": answer["camera_period_s"]}

    def close(self) -> None:
        if self.robot is not None:
            self.robot.close()
        for s in self._subs:
            s.unregister()
        if self._setup_pub is not None:
            self._setup_pub.unregister()
        self._subs.clear()


def connect_task(request: SceneRequest, master_uri: str) -> RosTaskRig:
    """The connector of ``--robot ros`` (installed by the command line)."""
    return RosTaskRig(request, master_uri)

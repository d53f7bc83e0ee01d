"""Live mode: show a running session in the browser, with an abort button wired to its safety stop.

A task loop creates a :class:`LiveViewer` and calls :meth:`LiveViewer.update` once per control step
with the same channels as :meth:`dressbot.experiments.episode.EpisodeRecorder.record`. Updates are
sent at most ``max_rate_hz`` times a second, so the viewer never slows the loop down much.

:class:`DemoSession` is a small stand-in assistant session (no garment physics: a Baxter arm waving
through four FSM states under the real :class:`~dressbot.control.safety.SafetyMonitor`); ``dressbot view
--demo`` runs it, and the browser test clicks its abort button.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dressbot.core.checks import check_array
from dressbot.core.errors import SafetyStop
from dressbot.experiments.episode import Frame, Segment
from dressbot.viewer.app import AbortTarget, ViewerApp, ViewerConfig


class LiveViewer:
    """The viewer page of a running session.

    Args:
        model: MuJoCo model of the scene (or None).
        segments: ``{name: (kind, rgba)}`` capsule proxies, as for the episode recorder.
        force_names: forces to plot.
        camera_names: cameras whose images are shown.
        abort_target: the session the abort button stops (or None: no button).
        config: host, port, plot window.
        max_rate_hz: most page updates a second.
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        segments: Mapping[str, tuple[str, Sequence[float]]] | None = None,
        force_names: Sequence[str] = (),
        camera_names: Sequence[str] = (),
        abort_target: AbortTarget | None = None,
        config: ViewerConfig | None = None,
        max_rate_hz: float = 30.0,
    ) -> None:
        segs = dict(segments or {})
        config = config or ViewerConfig()
        self.app = ViewerApp(
            model=model,
            segment_names=list(segs),
            segment_rgba=[v[1] for v in segs.values()],
            force_names=force_names,
            camera_names=camera_names,
            config=config,
        )
        if abort_target is not None:
            self.app.add_abort(abort_target)
        self.force_names = list(force_names)
        self._period_s = 1.0 / max_rate_hz
        self._last_sent = -np.inf
        self._steps = 0
        self._history: collections.deque[tuple[float, NDArray[np.float64]]] = collections.deque()
        self._image_ids: dict[str, int] = {}

    @property
    def url(self) -> str:
        return self.app.url

    def update(
        self,
        time_s: float,
        q_rad: Mapping[str, float] | None = None,
        qpos: ArrayLike | None = None,
        segments: Mapping[str, Segment | tuple[ArrayLike, ArrayLike, float]] | None = None,
        forces_n: Mapping[str, ArrayLike] | None = None,
        state: str | None = None,
        primitive: str | None = None,
        images: Mapping[str, NDArray[np.uint8]] | None = None,
        force: bool = False,
    ) -> bool:
        """Show one control step (see :meth:`EpisodeRecorder.record` for the channels).

        Forces enter the plot at every call; the page itself is updated at most ``max_rate_hz`` times a
        second of wall time (``force=True`` sends now).

        Returns:
            sent: whether the page was updated.
        """
        t = float(time_s)
        f = np.full((len(self.force_names), 3), np.nan)
        for name, v in (forces_n or {}).items():
            if name in self.force_names:
                f[self.force_names.index(name)] = check_array(v, f"forces_n[{name!r}]", shape=(3,))
        self._history.append((t, f))
        while self._history and self._history[0][0] < t - self.app.config.force_window_s:
            self._history.popleft()
        self._steps += 1
        now = time.perf_counter()
        if not force and now - self._last_sent < self._period_s:
            return False
        self._last_sent = now
        segs: dict[str, tuple[NDArray[np.float64], NDArray[np.float64], float]] = {}
        for name, value in (segments or {}).items():
            s = value if isinstance(value, Segment) else Segment(*value)
            segs[name] = (np.asarray(s.a, float), np.asarray(s.b, float), float(s.radius_m))
        frame = Frame(
            index=self._steps - 1,
            time_s=t,
            qpos=None if qpos is None else np.asarray(qpos, float),
            q_rad=dict(q_rad or {}),
            segments=segs,
            forces_n={k: np.asarray(v, float) for k, v in (forces_n or {}).items()},
            state=state or "",
            primitive=primitive or "",
        )
        keys = {}
        for cam in images or {}:
            self._image_ids[cam] = self._image_ids.get(cam, 0) + 1
            keys[cam] = self._image_ids[cam]
        hist_t = np.array([h[0] for h in self._history])
        hist_f = np.stack([h[1] for h in self._history])
        self.app.show(frame, images=images, image_keys=keys, force_history=(hist_t, hist_f))
        return True

    def close(self) -> None:
        """Stop the server."""
        self.app.close()


class DemoSession:
    """A stand-in assistant session for the viewer (implements :class:`AbortTarget`).

    A Baxter left arm moves through the FSM states ``approach -> align -> insert -> retreat`` (2 s each,
    looping) by a smooth joint-velocity command that passes through the real safety monitor; a fake
    "garment" tube hangs from the gripper and a sinusoidal force is reported. :meth:`request_abort`
    latches a ``user_abort`` stop in the monitor: at the next step the command raises
    :class:`SafetyStop`, the arm holds and ``state`` becomes ``"safety_stop"``.

    No dressing physics: this exercises the viewer, not a paper's method.
    """

    STATES: tuple[str, ...] = ("approach", "align", "insert", "retreat")
    STATE_DURATION_S = 2.0
    SEGMENTS: dict[str, tuple[str, tuple[float, float, float, float]]] = {
        "demo.sleeve": ("garment", (0.95, 0.45, 0.05, 1.0)),
        "demo.forearm": ("body", (0.85, 0.7, 0.6, 1.0)),
    }

    def __init__(self, dt_s: float = 0.02) -> None:
        from dressbot.control.safety import SafetyConfig, SafetyMonitor
        from dressbot.robots import get_robot

        self.robot = get_robot("baxter")
        self.mjcf = self.robot.mjcf()
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self.dt_s = float(dt_s)
        arm = self.robot.arms["left"]
        self.joint_names = list(arm.joint_names)
        self._qadr = [
            int(self.model.jnt_qposadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, n)])
            for n in self.joint_names
        ]
        self._tip = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, arm.tip_site)
        self.q_home = np.asarray(arm.home_rad, float)
        self.data.qpos[self._qadr] = self.q_home
        mujoco.mj_kinematics(self.model, self.data)
        self.monitor = SafetyMonitor(
            SafetyConfig(force_limit_n=40.0),
            lower_rad={"left": np.array([j.lower_rad for j in arm.joints])},
            upper_rad={"left": np.array([j.upper_rad for j in arm.joints])},
            velocity_limit_rad_s={"left": np.array([j.velocity_limit_rad_s for j in arm.joints])},
        )
        self._lock = threading.Lock()
        self.state = self.STATES[0]
        self.stop_event: SafetyStop | None = None
        self.time_s = 0.0

    def request_abort(self) -> None:
        """Latch a ``user_abort`` safety stop (thread-safe); the arm stops at the next step."""
        with self._lock:
            self.monitor.request_stop("user_abort", "abort button in the viewer")

    def step(self) -> dict[str, Any]:
        """Advance one control step; returns the channels for ``LiveViewer.update``/``EpisodeRecorder.record``."""
        t = self.time_s + self.dt_s
        q = self.data.qpos[self._qadr].copy()
        p_tip = self.data.site_xpos[self._tip].copy()
        force = np.array([0.0, 0.0, -4.0 - 3.0 * np.sin(2.0 * np.pi * 0.4 * t)])
        if self.stop_event is None:
            phase = int(t // self.STATE_DURATION_S) % len(self.STATES)
            self.state = self.STATES[phase]
            w = 2.0 * np.pi / (len(self.STATES) * self.STATE_DURATION_S)
            qd_cmd = 0.35 * w * np.cos(w * t + np.arange(7)) * np.array([1, 1, 1, 1, 0.5, 0.5, 0.5])
            try:
                with self._lock:
                    qd = self.monitor.filter("left", t, q, qd_cmd, p_tip, force)
            except SafetyStop as stop:
                self.stop_event = stop
                self.state = "safety_stop"
                qd = np.zeros(7)
            self.data.qpos[self._qadr] = q + qd * self.dt_s
        mujoco.mj_kinematics(self.model, self.data)
        self.data.time = t
        self.time_s = t
        tip = self.data.site_xpos[self._tip].copy()
        return {
            "time_s": t,
            "q_rad": dict(zip(self.joint_names, self.data.qpos[self._qadr].tolist(), strict=True)),
            "qpos": self.data.qpos.copy(),
            "segments": {
                "demo.sleeve": (tip, tip + np.array([0.0, 0.0, -0.25]), 0.05),
                "demo.forearm": (np.array([0.75, 0.35, 0.1]), np.array([0.75, 0.1, 0.1]), 0.035),
            },
            "forces_n": {"left": force if self.stop_event is None else np.zeros(3)},
            "state": self.state,
            "primitive": "demo_wave" if self.stop_event is None else "",
        }


def run_demo(
    viewer: LiveViewer,
    session: DemoSession,
    stop: threading.Event,
    duration_s: float | None = None,
    recorder: Any = None,
) -> None:
    """Drive ``session`` in real time, showing each step in ``viewer`` until ``stop`` is set."""
    t_wall = time.perf_counter()
    while not stop.is_set():
        ch = session.step()
        viewer.update(**ch)
        if recorder is not None:
            recorder.record(**ch)
        if duration_s is not None and session.time_s >= duration_s:
            return
        t_wall += session.dt_s
        delay = t_wall - time.perf_counter()
        if delay > 0:
            stop.wait(delay)

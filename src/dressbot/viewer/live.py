"""Live mode: show a running session in the browser, with an abort button wired to its safety stop.

A task loop creates a :class:`LiveViewer` and calls :meth:`LiveViewer.update` once per control step
with the same channels as :meth:`dressbot.experiments.episode.EpisodeRecorder.record`. Updates are
sent at most ``max_rate_hz`` times a second, so the viewer never slows the loop down much.

:class:`DemoSession` is a small stand-in assistant session (no garment physics: a Baxter arm waving
through four FSM states in a ``dressbot.sim`` world, under its
:class:`~dressbot.control.safety.SafetyMonitor`); ``dressbot view --demo`` runs it, and the browser test
clicks its abort button.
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

    A ``dressbot.sim`` world with a Baxter (base at z = 0.93 m): the left arm moves through the FSM states
    ``approach -> align -> insert -> retreat`` (2 s each, looping) by a smooth joint-velocity command
    that passes through the world's safety monitor; a synthetic garment force acts on the gripper and the
    arm's *estimated* force (the sensor model) is reported; a "sleeve" tube hangs from the gripper and an
    optional world camera is rendered. :meth:`request_abort` latches a ``user_abort`` stop in the monitor:
    the next command raises :class:`SafetyStop`, the arm holds and ``state`` becomes ``"safety_stop"``.

    No dressing physics: this exercises the viewer, not a paper's method.

    Args:
        dt_s: control period [s].
        seed: world seed (sensor noise).
        camera: render a 160 x 120 world camera image every ``image_every`` steps.
        image_every: steps between camera images.
    """

    STATES: tuple[str, ...] = ("approach", "align", "insert", "retreat")
    STATE_DURATION_S = 2.0
    SEGMENTS: dict[str, tuple[str, tuple[float, float, float, float]]] = {
        "demo.sleeve": ("garment", (0.95, 0.45, 0.05, 1.0)),
        "demo.forearm": ("body", (0.85, 0.7, 0.6, 1.0)),
    }
    CAMERA = "scene_cam"

    def __init__(self, dt_s: float = 0.02, seed: int = 0, camera: bool = False, image_every: int = 10) -> None:
        from dressbot.robots import get_robot
        from dressbot.sim import CameraSpec, SceneBuilder

        builder = SceneBuilder().add_robot("baxter", pos=(0.0, 0.0, 0.93))
        if camera:
            # looking along -x from in front of the robot; optical frame: z forward, x right, y down
            R = ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0))
            builder.add_camera(
                CameraSpec(self.CAMERA, pos=(2.6, 0.0, 1.3), R_parent_optical=R, fovy_deg=50.0, width=160, height=120)
            )
        self.world = builder.build(seed=seed)
        self.model, self.data = self.world.model, self.world.data
        self.camera_names = [self.CAMERA] if camera else []
        self.image_every = int(image_every)
        self.dt_s = float(dt_s)
        self._substeps = max(1, int(round(self.dt_s / self.world.timestep_s)))
        desc = get_robot("baxter").arms["left"]
        self.joint_names = list(desc.joint_names)
        self.arm = self.world.arm("left")
        self.arm.set_q(desc.home_rad)
        self.monitor = self.world.safety_monitors["baxter"]
        self._lock = threading.Lock()
        self.state = self.STATES[0]
        self.stop_event: SafetyStop | None = None
        self.time_s = 0.0
        self._k = 0

    def request_abort(self) -> None:
        """Latch a ``user_abort`` safety stop (thread-safe); the arm stops at the next step."""
        with self._lock:
            self.monitor.request_stop("user_abort", "abort button in the viewer")

    def step(self) -> dict[str, Any]:
        """Advance one control step; returns the channels for ``LiveViewer.update``/``EpisodeRecorder.record``."""
        t = self.time_s + self.dt_s
        if self.stop_event is None:
            phase = int(t // self.STATE_DURATION_S) % len(self.STATES)
            self.state = self.STATES[phase]
            self.arm.set_external_force((0.0, 0.0, -4.0 - 3.0 * np.sin(2.0 * np.pi * 0.4 * t)))
            w = 2.0 * np.pi / (len(self.STATES) * self.STATE_DURATION_S)
            qd_cmd = 0.35 * w * np.cos(w * t + np.arange(7)) * np.array([1, 1, 1, 1, 0.5, 0.5, 0.5])
            try:
                with self._lock:
                    self.arm.command_joint_velocities(qd_cmd)
            except SafetyStop as stop:  # the arm holds its position from here on
                self.stop_event = stop
                self.state = "safety_stop"
                self.arm.set_external_force(np.zeros(3))
        self.world.step(self._substeps)
        self.time_s = float(self.data.time)
        tip = self.arm.tip_pose().p
        channels: dict[str, Any] = {
            "time_s": self.time_s,
            "q_rad": dict(zip(self.joint_names, self.arm.q().tolist(), strict=True)),
            "qpos": self.data.qpos.copy(),
            "segments": {
                "demo.sleeve": (tip, tip + np.array([0.0, 0.0, -0.25]), 0.05),
                "demo.forearm": (np.array([0.75, 0.35, 1.0]), np.array([0.75, 0.1, 1.0]), 0.035),
            },
            "forces_n": {"left": self.arm.estimated_wrench()[:3].copy()},
            "state": self.state,
            "primitive": "demo_wave" if self.stop_event is None else "",
        }
        if self.camera_names and self._k % self.image_every == 0:
            channels["images"] = {self.CAMERA: self.world.camera(self.CAMERA).rgb()}
        self._k += 1
        return channels

    def close(self) -> None:
        """Release the world's renderers."""
        self.world.close()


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

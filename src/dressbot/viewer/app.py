"""The viewer page: a viser server with the 3-D scene, the task state, a force plot and camera images."""

from __future__ import annotations

import logging
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import mujoco
import numpy as np
from numpy.typing import NDArray

from dressbot.core.errors import InputError
from dressbot.experiments.episode import Frame
from dressbot.viewer.scene import MujocoScene, SegmentLayer

log = logging.getLogger(__name__)

#: how often the page re-reads the abort target's state [s]
STATE_POLL_S = 0.25


@runtime_checkable
class AbortTarget(Protocol):
    """What the abort button drives: a running assistant session.

    ``request_abort()`` must be thread-safe (it is called from the viewer's thread) and make the
    session's safety monitor stop the robot at its next control step; ``state`` is the session's
    current state label, shown beside the button.
    """

    state: str

    def request_abort(self) -> None: ...


@dataclass(frozen=True)
class ViewerConfig:
    """Viewer settings.

    Attributes:
        host: interface to serve on; ``127.0.0.1`` keeps the page local to this machine.
        port: TCP port (0: any free port).
        force_window_s: time span of the force plot [s].
        title: page heading.
    """

    host: str = "127.0.0.1"
    port: int = 8080
    force_window_s: float = 10.0
    title: str = "dressbot"


def _import_viser() -> Any:
    try:
        import viser
    except ModuleNotFoundError:
        raise InputError(
            "the viewer needs the optional package 'viser'", hint="pip install 'dressbot[viewer]'"
        ) from None
    return viser


class ViewerApp:
    """A viser server showing one scene.

    Args:
        model: MuJoCo model of the scene (robot, people, props), or None.
        segment_names: capsule proxies (garment components, body parts) drawn from recorded segments.
        segment_rgba: their colours, (S, 4) in [0, 1].
        force_names: forces plotted (their norm [N]).
        camera_names: cameras whose images are shown.
        config: host, port, plot window.
    """

    def __init__(
        self,
        model: mujoco.MjModel | None = None,
        segment_names: Sequence[str] = (),
        segment_rgba: Sequence[Sequence[float]] = (),
        force_names: Sequence[str] = (),
        camera_names: Sequence[str] = (),
        config: ViewerConfig = ViewerConfig(),
    ) -> None:
        viser = _import_viser()
        self.config = config
        self.server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
        self._lock = threading.RLock()
        self.force_names = list(force_names)
        self.camera_names = list(camera_names)
        self.last_frame: Frame | None = None
        srv = self.server
        srv.scene.set_up_direction("+z")
        self.scene = MujocoScene(srv, model) if model is not None else None
        if self.scene is None or not self.scene.has_plane:
            srv.scene.add_grid("/grid", width=4.0, height=4.0, cell_size=0.25, plane="xy")
        self.segments = SegmentLayer(srv, list(segment_names), list(segment_rgba))
        self._segment_names = list(segment_names)
        self._aim_camera()
        srv.gui.configure_theme(control_width="large")
        srv.gui.add_markdown(f"### {config.title}")
        self.status = srv.gui.add_markdown("waiting for the first frame ...")
        self.controls = srv.gui.add_folder("Controls")
        self.force_plot = None
        if self.force_names:
            x = np.zeros(1)
            palette = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"]
            series: list[dict[str, Any]] = [{"label": "t [s]"}]
            series += [
                {"label": f"|F| {n} [N]", "stroke": palette[i % len(palette)], "width": 2}
                for i, n in enumerate(self.force_names)
            ]
            self.force_plot = srv.gui.add_uplot(
                data=tuple([x] + [np.zeros(1) for _ in self.force_names]),
                series=tuple(series),
                title="forces",
                scales={"x": {"time": False}},
                aspect=1.8,
            )
        self.images: dict[str, Any] = {}
        for name in self.camera_names:
            self.images[name] = srv.gui.add_image(np.zeros((48, 64, 3), np.uint8), label=name)
        self._shown_image: dict[str, int] = {}
        self.abort_button: Any = None
        self.abort_target: AbortTarget | None = None
        self._closing = threading.Event()
        self._watcher: threading.Thread | None = None

    @property
    def url(self) -> str:
        """Address of the page."""
        return f"http://{self.config.host}:{self.server.get_port()}"

    def _aim_camera(self) -> None:
        lo, hi = self.scene.bounds() if self.scene is not None else (np.zeros(3), np.ones(3))
        centre = 0.5 * (lo + hi)
        span = max(float(np.max(hi - lo)), 0.5)
        cam = self.server.initial_camera
        cam.look_at = tuple(float(v) for v in centre)
        cam.position = tuple(float(v) for v in centre + np.array([1.1, -0.8, 0.6]) * span)

    def add_abort(self, target: AbortTarget) -> None:
        """Show an abort button that calls ``target.request_abort()``."""
        if not isinstance(target, AbortTarget):
            raise InputError("abort target: needs a request_abort() method and a state attribute")
        self.abort_target = target
        with self.controls:
            self.abort_button = self.server.gui.add_button(
                "ABORT", color="red", icon=None, hint="safety stop of the running session"
            )

        @self.abort_button.on_click
        def _(_event: Any) -> None:
            self.press_abort()

        def watch() -> None:  # the session changes state on its own (e.g. at its next poll): show it
            shown = None
            while not self._closing.wait(STATE_POLL_S):
                state = str(target.state)
                if state != shown:
                    shown = state
                    with self._lock:
                        self._refresh_status()

        self._watcher = threading.Thread(target=watch, name="dressbot-viewer-state", daemon=True)
        self._watcher.start()

    def press_abort(self) -> None:
        """What the ABORT button does: ``request_abort()`` on the target, then refresh the status."""
        if self.abort_target is None:
            raise InputError("press_abort: the viewer has no abort target (add_abort first)")
        log.warning("viewer: abort requested from the browser")
        self.abort_target.request_abort()
        with self._lock:
            self._refresh_status()

    def show(
        self,
        frame: Frame,
        images: Mapping[str, NDArray[np.uint8] | None] | None = None,
        image_keys: Mapping[str, int] | None = None,
        force_history: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> None:
        """Display one frame.

        Args:
            frame: the step to show.
            images: ``{camera: (H, W, 3) uint8}`` to show (None leaves a camera's image as it is).
            image_keys: ``{camera: id}`` of those images; an image whose id is already shown is not resent.
            force_history: ``(t (n,) [s], forces (n, F, 3) [N])`` for the plot (the window ending now).
        """
        # one atomic batch: clients apply the frame at once, and the event loop is woken once, not per message
        with self._lock, self.server.atomic():
            self.last_frame = frame
            if self.scene is not None and frame.qpos is not None:
                self.scene.set_qpos(frame.qpos)
            for name in self._segment_names:
                seg = frame.segments.get(name)
                if seg is None:
                    self.segments.set(name, None, None, 0.0)
                else:
                    self.segments.set(name, seg[0], seg[1], seg[2])
            for cam, img in (images or {}).items():
                key = (image_keys or {}).get(cam)
                if img is None or cam not in self.images or (key is not None and self._shown_image.get(cam) == key):
                    continue
                self.images[cam].image = img
                if key is not None:
                    self._shown_image[cam] = key
            if self.force_plot is not None and force_history is not None:
                t, f = force_history
                if t.size:
                    norms = np.linalg.norm(np.nan_to_num(np.asarray(f, float)), axis=-1)
                    self.force_plot.data = tuple([np.asarray(t, float)] + [norms[:, k] for k in range(norms.shape[1])])
            self._refresh_status()

    def _refresh_status(self) -> None:
        f = self.last_frame
        lines = []
        if f is not None:
            lines.append(f"**t** = {f.time_s:.2f} s · step {f.index}")
            lines.append(f"**state:** `{f.state or '-'}`  **primitive:** `{f.primitive or '-'}`")
            if f.forces_n:
                lines.append(" · ".join(f"|F| {k} = {np.linalg.norm(v):.1f} N" for k, v in f.forces_n.items()))
        if self.abort_target is not None:
            lines.append(f"**session:** `{self.abort_target.state}`")
        self.status.content = "\n\n".join(lines) or "no data"

    def close(self) -> None:
        """Stop the server."""
        self._closing.set()
        if self._watcher is not None:
            self._watcher.join(timeout=2.0)
        self.server.stop()

"""Play, pause and step a recorded episode in the viewer."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from dressbot.experiments.episode import Episode
from dressbot.viewer.app import Timeline, ViewerApp, ViewerConfig, label_spans

SPEEDS: tuple[str, ...] = ("0.25", "0.5", "1", "2", "4")


class EpisodePlayer:
    """Replays an :class:`~dressbot.experiments.episode.Episode` in a :class:`ViewerApp`.

    The playback clock is simulated time: :meth:`tick` advances it by ``dt_s`` of wall time times the
    speed and shows the last step at or before it. :meth:`start` runs ticks in a background thread.
    The slider is in seconds (an even grid of the episode's median step), so dragging it moves evenly
    through time even where the recording has gaps (the last step before a gap holds). The page's title
    is the episode's ``meta.task`` (e.g. "glove trial seed 2 (ours): success"), its initial camera the
    episode's ``meta.view`` (else framed on the garment and body segments at the first step), and the
    timeline under the controls shows the recorded states (else primitives) and events.

    Args:
        episode: the recording.
        config: viewer settings.
        loop: restart at the end instead of pausing.
    """

    def __init__(self, episode: Episode, config: ViewerConfig | None = None, loop: bool = False) -> None:
        self.episode = episode
        config = config or ViewerConfig()
        model = episode.load_model()
        self.app = ViewerApp(
            model=model,
            segment_names=episode.segment_names,
            segment_rgba=episode.header["segment_rgba"],
            force_names=episode.force_names,
            camera_names=episode.camera_names,
            config=ViewerConfig(
                host=config.host,
                port=config.port,
                force_window_s=config.force_window_s,
                title=f"{config.title}: {episode.meta.get('task', 'episode')}",
                view=config.view if config.view is not None else episode.view,
            ),
        )
        if self.app.config.view is None and episode.segment_names:  # frame on the segments at the start
            f0 = episode.frame(0)
            pts = [p for a, b, _ in f0.segments.values() for p in (a, b)]
            if pts:
                self.app.frame_on(np.asarray(pts))
        self.loop = loop
        self.index = 0
        self.playing = False
        self.speed = 1.0
        self._clock_s = float(episode.time_s[0])
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        gui = self.app.server.gui
        t = episode.time_s
        self.t0_s, self.t1_s = float(t[0]), float(t[-1])
        #: the slider's resolution [s]: the median recorded step (an even grid over the episode)
        self.slider_step_s = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        with self.app.controls:
            self.play_button = gui.add_button("Play / Pause", icon=None)
            row = gui.add_button_group("Step", options=("-10", "-1", "+1", "+10"))
            self.slider = gui.add_slider("t [s]", min=self.t0_s, max=max(self.t1_s, self.t0_s + self.slider_step_s),
                                         step=self.slider_step_s, initial_value=self.t0_s)
            self.speed_dropdown = gui.add_dropdown("speed", options=SPEEDS, initial_value="1")
        self.app.set_timeline(self._timeline())
        self._syncing = False

        @self.play_button.on_click
        def _(_e: Any) -> None:
            self.toggle()

        @row.on_click
        def _(e: Any) -> None:
            self.pause()
            self.step(int(e.target.value))

        @self.slider.on_update
        def _(_e: Any) -> None:
            if not self._syncing:
                self.seek_time(float(self.slider.value))

        @self.speed_dropdown.on_update
        def _(_e: Any) -> None:
            self.speed = float(self.speed_dropdown.value)

        self.seek(0)

    def _timeline(self) -> Timeline:
        ep = self.episode
        states = [ep.label(int(k)) for k in ep.state_idx]
        if not any(states):
            states = [ep.label(int(k)) for k in ep.primitive_idx]
        return Timeline(self.t0_s, self.t1_s, label_spans(ep.time_s, states), tuple(ep.events))

    def index_at(self, time_s: float) -> int:
        """The last recorded step at or before ``time_s`` (the first step before the start)."""
        i = int(np.searchsorted(self.episode.time_s, float(time_s) + 1e-9, side="right")) - 1
        return int(np.clip(i, 0, len(self.episode) - 1))

    def seek_time(self, time_s: float) -> None:
        """Show the scene at ``time_s`` [s] (the last step at or before it)."""
        self.seek(self.index_at(time_s))
        self._clock_s = float(np.clip(time_s, self.t0_s, self.t1_s))

    # -- control ----------------------------------------------------------------------------------
    def play(self) -> None:
        if self.index >= len(self.episode) - 1:
            self.seek(0)
        self.playing = True

    def pause(self) -> None:
        self.playing = False

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def step(self, n: int = 1) -> None:
        """Move ``n`` recorded steps (negative: back), clamped to the episode."""
        self.seek(self.index + n)

    def seek(self, i: int) -> None:
        """Show step ``i`` (clamped to ``[0, T)``)."""
        ep = self.episode
        i = int(np.clip(i, 0, len(ep) - 1))
        self.index = i
        self._clock_s = float(ep.time_s[i])
        frame = ep.frame(i)
        images, keys = {}, {}
        for cam in ep.camera_names:
            steps = ep.image_steps(cam)
            j = int(np.searchsorted(steps, i, side="right")) - 1
            if j >= 0 and self.app._shown_image.get(cam) != j:
                images[cam] = ep.image(cam, i)
                keys[cam] = j
        t0 = frame.time_s - self.app.config.force_window_s
        lo = int(np.searchsorted(ep.time_s, t0, side="left"))
        history = (ep.time_s[lo : i + 1], ep.force_n[lo : i + 1].astype(np.float64))
        self.app.show(frame, images=images, image_keys=keys, force_history=history)
        self._syncing = True
        try:
            self.slider.value = float(ep.time_s[i])
        finally:
            self._syncing = False

    def tick(self, dt_s: float) -> None:
        """Advance the playback clock by ``dt_s`` of wall time (times the speed) when playing."""
        if not self.playing:
            return
        ep = self.episode
        self._clock_s += dt_s * self.speed
        # a step recorded at t is due at clock t (1 ns slack for times accumulated in floating point)
        i = int(np.searchsorted(ep.time_s, self._clock_s + 1e-9, side="right")) - 1
        if i >= len(ep) - 1:
            if self.loop:
                self.seek(0)
                return
            self.seek(len(ep) - 1)
            self.pause()
            return
        if i != self.index:
            clock = self._clock_s
            self.seek(i)
            self._clock_s = clock

    # -- thread -----------------------------------------------------------------------------------
    def start(self, fps: float = 30.0) -> None:
        """Run playback ticks at ``fps`` in a background thread."""

        def run() -> None:
            last = time.perf_counter()
            while not self._stop.wait(1.0 / fps):
                now = time.perf_counter()
                self.tick(now - last)
                last = now

        self._thread = threading.Thread(target=run, name="dressbot-playback", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop playback and the server."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.app.close()

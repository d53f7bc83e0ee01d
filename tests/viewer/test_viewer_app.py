"""Viewer without a browser: scene poses follow qpos, playback steps/plays, live throttling, demo abort."""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

import dressbot.sim  # noqa: F401  (selects the GL backend before rendering)
from dressbot.core.errors import InputError
from dressbot.experiments.episode import EpisodeRecorder, load_episode
from dressbot.viewer.app import AbortTarget, ViewerApp, ViewerConfig
from dressbot.viewer.live import DemoSession, LiveViewer
from dressbot.viewer.playback import EpisodePlayer

pytest.importorskip("viser")
CFG = ViewerConfig(port=0)


@pytest.fixture(scope="module")
def demo_episode(tmp_path_factory: pytest.TempPathFactory) -> Path:
    session = DemoSession()
    rec = EpisodeRecorder(joint_names=session.joint_names, segments=session.SEGMENTS, force_names=["left"],
                          camera_names=["cam"], model=session.model, meta={"task": "demo"}, image_every=10)
    for k in range(100):
        ch = session.step()
        img = np.full((24, 32, 3), 2 * k, np.uint8)
        rec.record(**ch, images={"cam": img})
    return rec.save(tmp_path_factory.mktemp("ep") / "demo.episode.npz")


def test_scene_body_frames_follow_forward_kinematics(demo_episode: Path) -> None:
    ep = load_episode(demo_episode)
    player = EpisodePlayer(ep, config=CFG)
    try:
        scene = player.app.scene
        assert scene is not None and scene.n_drawn_bodies > 20
        player.seek(80)
        ref = mujoco.MjData(scene.model)
        ref.qpos[:] = ep.qpos[80]
        mujoco.mj_kinematics(scene.model, ref)
        bid = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, "left_hand")
        frame = scene._frames[bid]
        np.testing.assert_allclose(frame.position, ref.xpos[bid], atol=1e-6)
        np.testing.assert_allclose(np.abs(np.dot(frame.wxyz, ref.xquat[bid])), 1.0, atol=1e-6)
    finally:
        player.close()


def test_playback_seek_step_and_tick(demo_episode: Path) -> None:
    ep = load_episode(demo_episode)
    player = EpisodePlayer(ep, config=CFG)
    try:
        assert player.app.last_frame is not None and player.app.last_frame.index == 0
        player.step(10)
        assert player.index == 10 and player.slider.value == pytest.approx(ep.time_s[10])  # the slider is in s
        assert player.app.last_frame.state == ep.frame(10).state
        player.step(-50)
        assert player.index == 0
        player.tick(1.0)  # paused: nothing moves
        assert player.index == 0
        player.play()
        player.tick(0.5)  # 0.5 s of wall time at speed 1 = 0.5 s of the 0.02 s steps
        assert player.index == 25
        player.speed = 2.0
        player.tick(0.5)
        assert player.index == 75
        player.tick(10.0)
        assert player.index == len(ep) - 1 and not player.playing  # paused at the end
        assert player.app._shown_image["cam"] == 9  # the last stored image (every 10th step)
    finally:
        player.close()


def test_demo_session_abort_latches_a_user_abort_stop() -> None:
    session = DemoSession()
    assert isinstance(session, AbortTarget)
    q0 = session.arm.q()
    for _ in range(10):
        session.step()
    assert session.state == "approach"
    moved = float(np.abs(session.arm.q() - q0).max())
    assert moved > 1e-3  # it was moving
    session.request_abort()
    ch = session.step()
    assert session.state == "safety_stop" == ch["state"]
    assert session.stop_event is not None and session.stop_event.reason == "user_abort"
    assert {(e.arm, e.reason) for e in session.monitor.events} == {("left", "user_abort"), ("right", "user_abort")}
    q_stop = session.arm.q()
    for _ in range(25):
        session.step()
    assert float(np.abs(session.arm.q() - q_stop).max()) < 0.1 * moved  # it holds (servo settling only)
    assert session.state == "safety_stop"
    session.close()


def test_demo_session_renders_its_camera() -> None:
    session = DemoSession(camera=True, image_every=2)
    try:
        imgs = [session.step().get("images") for _ in range(3)]
    except Exception as exc:  # no GL stack on this machine
        pytest.skip(f"no offscreen rendering: {exc}")
    finally:
        session.close()
    assert imgs[1] is None and imgs[0] is not None and imgs[2] is not None
    img = imgs[0][DemoSession.CAMERA]
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8 and img.std() > 5


class _StandIn:
    def __init__(self) -> None:
        self.state = "idle"

    def request_abort(self) -> None:
        self.state = "aborted"


def test_live_viewer_throttles_and_keeps_the_force_window() -> None:
    viewer = LiveViewer(None, force_names=["left"], abort_target=_StandIn(),
                        config=ViewerConfig(port=0, force_window_s=1.0), max_rate_hz=1e-3)
    try:
        sent = [viewer.update(0.1 * k, forces_n={"left": (0, 0, k)}) for k in range(30)]
        assert sent[0] and not any(sent[1:])  # one page update, then throttled
        assert viewer.update(3.0, forces_n={"left": (0, 0, 1)}, state="x", force=True)
        times = [t for t, _ in viewer._history]
        assert min(times) >= 2.0 - 1e-9 and max(times) == 3.0
        assert viewer.app.last_frame is not None and viewer.app.last_frame.state == "x"
    finally:
        viewer.close()


def test_abort_target_must_fit_the_protocol() -> None:
    app = ViewerApp(config=CFG)
    try:
        with pytest.raises(InputError, match="request_abort"):
            app.add_abort(object())  # type: ignore[arg-type]
    finally:
        app.close()


def test_abort_button_drives_the_shoe_assistant_session() -> None:
    session_mod = pytest.importorskip("dressbot.tasks.shoe.session")
    from dressbot.hri.grammar import Command

    session = session_mod.AssistantSession()
    assert isinstance(session, AbortTarget)
    session.handle_command(Command("start", "let's start"))
    session.handle_command(Command("blue", "take the blue shoe"))
    assert session.state not in ("abort", "")
    app = ViewerApp(config=CFG)
    try:
        app.add_abort(session)
        app.press_abort()  # what a click on ABORT does (the browser test clicks the real button)
        session.poll()  # the session handles queued requests at its next poll
        assert session.state == "abort"
        deadline = time.monotonic() + 5.0
        while "`abort`" not in app.status.content and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "**session:** `abort`" in app.status.content  # the page follows the session's state
    finally:
        app.close()

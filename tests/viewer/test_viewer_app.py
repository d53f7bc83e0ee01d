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


def test_free_camera_pose_is_mujocos() -> None:
    """The page's initial camera sits where MuJoCo's free camera of the same view does."""
    from dressbot.viewer.app import free_camera_pose

    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='0.1'/></worldbody></mujoco>")
    data = mujoco.MjData(model)
    view = {"lookat": (0.7, -0.1, 0.9), "distance_m": 1.8, "azimuth_deg": 210.0, "elevation_deg": -35.0}
    cam = mujoco.MjvCamera()
    cam.lookat[:] = view["lookat"]
    cam.distance, cam.azimuth, cam.elevation = view["distance_m"], view["azimuth_deg"], view["elevation_deg"]
    scn = mujoco.MjvScene(model, maxgeom=10)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), None, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    look, pos = free_camera_pose(view)
    np.testing.assert_allclose(look, view["lookat"])
    np.testing.assert_allclose(pos, 0.5 * (scn.camera[0].pos + scn.camera[1].pos), atol=1e-5)
    with pytest.raises(InputError):
        free_camera_pose({"lookat": (0, 0, 0)})


def test_timeline_spans_events_and_cursor() -> None:
    from dressbot.viewer.app import Timeline, label_spans, recent_events_markdown, timeline_html

    t = np.arange(6) * 0.5
    spans = label_spans(t, ["", "reach", "reach", "dress", "dress", "dress"])
    assert spans == ((0.5, 1.5, "reach"), (1.5, 2.5, "dress"))  # a span ends where the next starts
    tl = Timeline(0.0, 2.5, spans, ((1.0, "contact", "sleeve <at> hand"), (2.0, "end", "success")))
    html = timeline_html(tl, 1.25)
    assert 'left:50.00%' in html and "reach" in html and "dress" in html  # the cursor at 1.25 of 2.5 s
    assert "sleeve &lt;at&gt; hand" in html and "<at>" not in html  # escaped
    assert recent_events_markdown(tl.events, 0.5) == "*events:* none yet"
    assert "contact" in recent_events_markdown(tl.events, 1.5) and "end" not in recent_events_markdown(tl.events, 1.5)


def test_replay_frames_the_view_follows_mocap_and_draws_arrows(tmp_path: Path) -> None:
    """An episode's recorded view is the page's camera; mocap bodies move; force arrows start at the grasp."""
    xml = ("<mujoco><worldbody><body name='person' mocap='true'><geom type='sphere' size='0.1'/></body>"
           "<body name='arm'><joint name='j' type='hinge'/><geom type='capsule' fromto='0 0 0 0.3 0 0' size='0.02'/>"
           "</body></worldbody></mujoco>")
    view = {"lookat": [0.5, 0.0, 1.0], "distance_m": 2.0, "azimuth_deg": 150.0, "elevation_deg": -25.0}
    rec = EpisodeRecorder(force_names=["left"], mjcf=xml, meta={"task": "glove trial seed 2 (ours)", "view": view})
    for k in range(5):
        rec.record(0.1 * k, qpos=[0.1 * k], mocap_pos=[[0.0, 0.2 * k, 1.0]], mocap_quat=[[1.0, 0, 0, 0]],
                   forces_n={"left": [0.0, 0.0, -5.0 * k]}, force_at_m={"left": [0.3, 0.0, 0.0]},
                   primitive="pulling on wrist")
    player = EpisodePlayer(load_episode(rec.save(tmp_path / "m.episode.npz")), config=CFG)
    try:
        app = player.app
        assert app.config.title == "dressbot: glove trial seed 2 (ours)"
        np.testing.assert_allclose(app.server.initial_camera.look_at, view["lookat"])
        assert app.server.initial_camera.fov == pytest.approx(np.deg2rad(45.0))  # MuJoCo's free camera
        assert app.timeline.spans == ((0.0, 0.4, "pulling on wrist"),)  # primitives when no state is recorded
        assert not app.arrows["left"].visible  # 0 N at the first step
        player.seek_time(0.31)  # between steps: the step at 0.3 s holds
        assert player.index == 3
        bid = mujoco.mj_name2id(app.scene.model, mujoco.mjtObj.mjOBJ_BODY, "person")
        np.testing.assert_allclose(app.scene._frames[bid].position, [0.0, 0.6, 1.0], atol=1e-6)
        arrow = app.arrows["left"]
        assert arrow.visible
        np.testing.assert_allclose(arrow.points[0], [[0.3, 0, 0], [0.3, 0, -15.0 * 0.02]], atol=1e-6)
        assert "|F| left: <b>15.0 N</b> at t = 0.30 s" in app.force_legend.content  # no hover needed
    finally:
        player.close()


def test_press_abort_latches_the_button() -> None:
    from dressbot.viewer.app import ABORT_LATCHED

    session = DemoSession()
    viewer = LiveViewer(session.model, force_names=["left"], abort_target=session, config=CFG)
    try:
        viewer.app.press_abort()
        button = viewer.app.abort_button
        assert button.label == ABORT_LATCHED and button.disabled
        assert "abort latched" in viewer.app.status.content
        viewer.update(**session.step(), force=True)
        assert session.state == "safety_stop"
    finally:
        viewer.close()
        session.close()

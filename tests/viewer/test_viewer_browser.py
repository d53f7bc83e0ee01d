"""The viewer in a real browser: headless chromium shows the scene, and a click on ABORT stops the session."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from _cdp import Browser, find_chromium

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(find_chromium() is None, reason="needs Debian chromium (scripts/setup.sh installs it)"),
]

#: the first WebGL frame takes ~10-15 s in software rendering here; poll up to this long
WEBGL_TIMEOUT_S = 45.0


def _decode(png: bytes) -> np.ndarray:
    import cv2

    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]  # RGB


def _save(rgb: np.ndarray, path: Path) -> None:
    import cv2

    cv2.imwrite(str(path), rgb[:, :, ::-1])


def _scene_pixels(rgb: np.ndarray) -> tuple[int, int]:
    """(orange garment pixels, red robot pixels) in the 3-D area.

    The area excludes the control panel (right third) and viser's notification box (top left, which has
    an orange stripe). Baxter's links are red and black in its MJCF materials; red is counted.
    """
    h, w = rgb.shape[:2]
    view = rgb.astype(int)
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    area = np.ones((h, w), bool)
    area[:, int(w * 0.66) :] = False
    area[: int(h * 0.3), : int(w * 0.3)] = False
    orange = (r > 170) & (g > 60) & (g < 170) & (b < 80) & area
    robot = (r > 120) & (g < 60) & (b < 60) & area
    return int(orange.sum()), int(robot.sum())


def _wait_for_scene(browser: Browser) -> np.ndarray:
    """Poll screenshots until the robot and the garment capsule are drawn; the last screenshot (RGB)."""
    deadline = time.monotonic() + WEBGL_TIMEOUT_S
    rgb = None
    while time.monotonic() < deadline:
        time.sleep(1.0)
        rgb = _decode(browser.screenshot_png())
        orange, robot = _scene_pixels(rgb)
        if orange > 30 and robot > 500:
            break
    assert rgb is not None
    return rgb


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    """One headless chromium for the module (its software WebGL warms up once)."""
    b = Browser()
    try:
        yield b
    finally:
        b.close()


def test_page_shows_the_scene_and_abort_stops_the_session(tmp_path: Path, browser: Browser) -> None:
    from dressbot.viewer.app import ViewerConfig
    from dressbot.viewer.live import DemoSession, LiveViewer, run_demo

    session = DemoSession()
    viewer = LiveViewer(session.model, segments=session.SEGMENTS, force_names=["left"], abort_target=session,
                        config=ViewerConfig(port=0))
    stop = threading.Event()
    loop = threading.Thread(target=run_demo, args=(viewer, session, stop), daemon=True)
    loop.start()
    try:
        browser.navigate(viewer.url)
        rgb = _wait_for_scene(browser)
        _save(rgb, tmp_path / "viewer.png")
        assert rgb.std() > 10, "screenshot is blank"
        orange, robot = _scene_pixels(rgb)
        assert robot > 500, f"robot not visible in the screenshot ({robot} px)"
        assert orange > 30, f"garment proxy not visible in the screenshot ({orange} px)"
        assert session.state in DemoSession.STATES

        rect = browser.evaluate(
            "(() => { const b = [...document.querySelectorAll('button')].find(e => e.innerText.trim() === 'ABORT');"
            " if (!b) return null; const r = b.getBoundingClientRect();"
            " return [r.left + r.width / 2, r.top + r.height / 2]; })()"
        )
        assert rect is not None, "no ABORT button on the page"
        browser.click(*rect)
        deadline = time.monotonic() + 10.0
        while session.state != "safety_stop" and time.monotonic() < deadline:
            time.sleep(0.1)
        assert session.state == "safety_stop"
        assert session.stop_event is not None and session.stop_event.reason == "user_abort"
        assert {(e.arm, e.reason) for e in session.monitor.events} == {("left", "user_abort"), ("right", "user_abort")}
        q_stopped = session.arm.q()
        deadline = time.monotonic() + 10.0
        text = ""
        while "safety_stop" not in text and time.monotonic() < deadline:
            time.sleep(0.2)
            text = browser.evaluate("document.body.innerText")
        assert "safety_stop" in text, "the page does not show the stopped state"
        assert float(np.abs(session.arm.q() - q_stopped).max()) < 0.02  # the arm holds [rad]
    finally:
        stop.set()
        loop.join(timeout=5)
        browser.navigate("about:blank")
        viewer.close()
        session.close()

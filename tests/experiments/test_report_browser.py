"""The report's scene pictures load in a real browser (headless chromium): every image decodes."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "viewer"))
from _cdp import Browser, find_chromium  # noqa: E402

from dressbot.experiments.filmstrip import ExternalView, FilmstripConfig, trial_filmstrip  # noqa: E402
from dressbot.experiments.report import ReportMeta, SectionOutcome, write_report  # noqa: E402
from dressbot.experiments.report_types import ReportSection  # noqa: E402

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(find_chromium() is None, reason="needs Debian chromium (scripts/setup.sh installs it)"),
]


def _scene(ending: str):
    """A short Baxter motion, recorded as a report filmstrip would be."""
    from dressbot.sim import MujocoRobot, SceneBuilder

    def run(rec):
        b = SceneBuilder()
        b.add_robot("baxter", pos=(0.0, 0.0, 0.93))  # on its pedestal: on the floor the arm hits it
        robot = MujocoRobot(b.build(), "baxter", control_period_s=0.02)
        for _ in range(60):
            robot.arm("left").command_joint_velocities(np.array([0.3, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0]))
            robot.step()
        return ending, "a scene"

    return run


def test_report_scene_images_load(tmp_path) -> None:
    cfg = FilmstripConfig(ExternalView((0.5, 0.0, 1.0), 2.2, 150.0, -20.0))
    figs = [trial_filmstrip(_scene(e), cfg, tmp_path / "glove" / f"scene_{k}.png", "test")
            for k, e in (("success", "success"), ("failure", "failure: safety stop"))]
    assert all(f is not None for f in figs)
    section = ReportSection(key="glove", title="glove", summary={}, figures=[f for f in figs if f is not None])
    meta = ReportMeta(profile="tiny", created_utc="2026-01-01T00:00:00Z", dressbot_version="test")
    html = write_report(tmp_path, [SectionOutcome("glove", "ok", section=section)], meta)["html"]
    text = html.read_text(encoding="utf-8")
    assert "figure missing" not in text and "ending: failure: safety stop" in text
    browser = Browser(html.resolve().as_uri())
    try:
        deadline = time.monotonic() + 20.0
        widths: list[int] = []
        while time.monotonic() < deadline:
            widths = browser.evaluate(
                "Array.from(document.images).map(i => i.complete ? i.naturalWidth : -1)") or []
            if widths and all(w >= 0 for w in widths):
                break
            time.sleep(0.25)
    finally:
        browser.close()
    assert len(widths) == 2
    assert all(w > 0 for w in widths), widths  # 0: the browser could not decode the image

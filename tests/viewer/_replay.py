"""What every system's episode must show when replayed (shared by the per-system replay tests)."""

from __future__ import annotations

import mujoco
import numpy as np

from dressbot.experiments.episode import Episode
from dressbot.viewer.app import ViewerConfig
from dressbot.viewer.playback import EpisodePlayer


def replays(ep: Episode, title: str, labels: set[str]) -> None:
    """Load ``ep`` in the player; check the page's title, timeline, scene poses, images and arrows."""
    assert len(ep) >= 3
    np.testing.assert_allclose(np.diff(ep.time_s), ep.time_s[1] - ep.time_s[0], rtol=1e-6)  # an even grid
    player = EpisodePlayer(ep, config=ViewerConfig(port=0))
    try:
        app = player.app
        assert title in ep.meta["task"] and app.config.title.endswith(ep.meta["task"])
        assert app.config.view == ep.view is not None  # framed as the filmstrip's external view
        shown = {label for _, _, label in app.timeline.spans}
        assert labels <= shown, f"timeline labels {shown} lack {labels - shown}"
        assert app.timeline.events and app.timeline.events[-1][1] == "end"
        scene = app.scene
        assert scene is not None
        moved_at = []
        for i in (0, len(ep) // 2, len(ep) - 1):
            player.seek_time(float(ep.time_s[i]))
            assert player.index == i
            ref = mujoco.MjData(scene.model)
            ref.qpos[:] = ep.qpos[i]
            if ep.mocap_pos is not None:
                ref.mocap_pos[:], ref.mocap_quat[:] = ep.mocap_pos[i], ep.mocap_quat[i]
            mujoco.mj_kinematics(scene.model, ref)
            for b, frame in scene._frames.items():
                np.testing.assert_allclose(frame.position, ref.xpos[b], atol=1e-5)
            moved_at.append(ref.xpos.copy())
            f = ep.frame(i)
            for name, arrow in app.arrows.items():
                if name in f.forces_n and name in f.force_at_m and np.linalg.norm(f.forces_n[name]) > 0.05:
                    assert arrow.visible
                    np.testing.assert_allclose(arrow.points[0, 0], f.force_at_m[name], atol=1e-5)
        assert float(np.abs(moved_at[-1] - moved_at[0]).max()) > 0.01  # the scene moves during the replay [m]
        assert ep.camera_names and all(len(ep.image_steps(c)) >= 2 for c in ep.camera_names)
        assert all(ep.image(c, len(ep) - 1).shape[0] <= 96 for c in ep.camera_names)  # downscaled
        assert app.images and all(c in app._shown_image for c in ep.camera_names)
    finally:
        player.close()

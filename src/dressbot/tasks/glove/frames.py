"""Frames for contact sheets: one rendered RGB image of the torso camera per selected primitive."""

from __future__ import annotations

from dressbot.sim.interfaces import CameraInterface
from dressbot.tasks.glove.trial_log import TrialLog


class FrameRecorder:
    """Keeps labelled RGB frames of ``camera`` in ``log.frames``.

    Args:
        camera: the torso camera (None: nothing is recorded).
        log: the trial's log.
    """

    def __init__(self, camera: CameraInterface | None, log: TrialLog) -> None:
        self.camera = camera
        self.log = log

    def snapshot(self, label: str) -> None:
        if self.camera is not None:
            self.log.frames.append((label, self.camera.rgb()))

"""Browser viewer of recorded and live dressing trials (``dressbot view``), built on ``viser``.

Importing this package loads nothing heavy; ``viser`` is imported when a viewer is created (install
the extra: ``pip install 'dressbot[viewer]'``).

- :class:`dressbot.viewer.app.ViewerApp`: the page (3-D scene, state, force plot, camera images).
- :class:`dressbot.viewer.playback.EpisodePlayer`: play/pause/step a recorded episode.
- :class:`dressbot.viewer.live.LiveViewer`: show a running session; an abort button calls its
  ``request_abort()`` (:class:`dressbot.viewer.live.AbortTarget`).
"""

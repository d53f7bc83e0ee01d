"""Shared pytest setup: headless rendering and the src layout."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

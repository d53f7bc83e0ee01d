"""Motion planning: DMPs (seed 001), image-space planners, IK and the papers' motion plans.

Submodules are imported on use (``from dressbot.planning.dmp import PositionDMP``); importing this
package loads nothing heavy.
"""

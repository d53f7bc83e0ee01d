"""Seed 001: robot-assisted T-shirt dressing with Dynamic Movement Primitives.

Modules: :mod:`~.trajectory` (demonstration file format), :mod:`~.teach` (teaching phase),
:mod:`~.system` (learning, generalisation, execution), :mod:`~.kinect` (camera, calibration, landmark
picking), :mod:`~.mannequin` (stand-in mannequin), :mod:`~.detector` (force-based failure detection),
:mod:`~.experiments` (Fig. 6/7 protocols), :mod:`~.report`, :mod:`~.cli`. See ``docs/tshirt.md``.
"""

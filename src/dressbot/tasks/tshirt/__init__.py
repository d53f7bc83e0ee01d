"""Seed 001: robot-assisted T-shirt dressing with Dynamic Movement Primitives.

Modules: :mod:`~.trajectory` (demonstration file format), :mod:`~.teach` (the scripted teacher),
:mod:`~.system` (scenario, learning, generalisation), :mod:`~.execution` (the teaching run and the trial on
a robot, through the robot protocol, with failure detection), :mod:`~.scene` (the scene and the robot
backends), :mod:`~.kinect` (camera calibration, landmark picking), :mod:`~.mannequin` (the mannequin in the
robot frame), :mod:`~.detector` (force-based failure detection), :mod:`~.experiments` (Fig. 6/7 protocols),
:mod:`~.report`, :mod:`~.cli`. See ``docs/tshirt.md``.
"""

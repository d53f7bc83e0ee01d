"""Perception: cameras and deprojection, colour segmentation, body-part forests, joint extraction, calibration.

Sub-modules are imported explicitly (``from dressbot.perception.calibration import ...``); this package
imports nothing heavy.
"""

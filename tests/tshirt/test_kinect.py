"""Kinect-to-Baxter calibration from rendered images: the marker is drawn in the scene, detected by colour in
the rendered RGB image and located with the rendered depth (issue 12: no projected synthetic markers)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dressbot.core.rng import substream
from dressbot.core.transforms import invert_transform, make_transform, transform_points
from dressbot.tasks.tshirt.kinect import calibrate, detect_marker
from dressbot.tasks.tshirt.scene import open_setup
from dressbot.tasks.tshirt.system import TShirtScenario


@pytest.fixture(scope="module")
def setup():
    s = open_setup("sim", TShirtScenario(), 0.0, 0)
    yield s
    s.robot.close()


def _T_cam_robot(setup) -> np.ndarray:
    base = setup.robot.base_pose()
    return invert_transform(np.asarray(setup.camera.T_world_camera)) @ make_transform(base.R, base.p)


def test_rendered_marker_is_detected_at_its_centre(setup):
    """A 2 cm ball at 1.0-1.3 m: the centroid is sub-pixel (1 px ~ 3 mm there) and the front depth plus the
    radius gives the centre; within 3 mm of the true camera-frame centre."""
    K = np.asarray(setup.camera.K)
    for p_robot in ([0.6, 0.1, 0.2], [0.8, -0.25, 0.0], [0.45, 0.3, 0.3]):
        setup.marker.place(p_robot)
        rgb, depth = setup.camera.rgbd()
        found = detect_marker(np.asarray(rgb), np.asarray(depth, dtype=float), K, setup.marker.rgb,
                              setup.marker.radius_m)
        true = transform_points(_T_cam_robot(setup), np.asarray([p_robot], dtype=float))[0]
        assert found is not None
        assert np.linalg.norm(found - true) < 0.003, (p_robot, found, true)
    setup.marker.hide()
    rgb, depth = setup.camera.rgbd()
    assert detect_marker(np.asarray(rgb), np.asarray(depth, dtype=float), K, setup.marker.rgb,
                         setup.marker.radius_m) is None


def test_calibration_from_detections_maps_camera_points_to_the_robot(setup):
    """Horn's method on the detected markers (3 mm depth noise, 1 mm FK noise over 10 points): a camera-frame
    point maps to within 5 mm of its true robot-frame position; the marker is hidden afterwards."""
    cam = TShirtScenario().kinect
    cal = calibrate(setup.camera, setup.marker, cam, substream(7, "perception"))
    T_rc = invert_transform(_T_cam_robot(setup))
    p_cam = np.array([[0.0, 0.0, 1.0], [0.2, 0.1, 1.3], [-0.2, 0.15, 1.1]])
    err = np.linalg.norm(cal.apply(p_cam) - transform_points(T_rc, p_cam), axis=1)
    assert err.max() < 0.005, err
    assert cal.rms_m < 0.005
    rgb, depth = setup.camera.rgbd()
    assert detect_marker(np.asarray(rgb), np.asarray(depth, dtype=float), np.asarray(setup.camera.K),
                         setup.marker.rgb, setup.marker.radius_m) is None


def test_calibration_fails_clearly_with_fewer_than_three_markers_seen(setup):
    from dressbot.core.errors import PerceptionError

    cam = replace(TShirtScenario().kinect, n_calibration_points=2)
    with pytest.raises(PerceptionError, match="saw the marker at 2 of 2 points"):
        calibrate(setup.camera, setup.marker, cam, substream(7, "perception"))

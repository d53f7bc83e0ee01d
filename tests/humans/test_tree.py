"""humans._tree's rotation helpers: the fast single-pose ones equal core.transforms / pytransform3d."""

from __future__ import annotations

import numpy as np
import pytransform3d.rotations as pr

from dressbot.core.transforms import rot_x, rot_y, rot_z
from dressbot.humans._tree import _axis_angle_matrices, _axis_angle_matrix, _principal_matrix

EPS = float(np.finfo(float).eps)


def test_single_pose_rotations_equal_the_library_ones(rng):
    angles = np.r_[0.0, np.pi, -np.pi / 2, rng.uniform(-4, 4, 20)]
    for a in angles:
        for axis, ref in enumerate((rot_x, rot_y, rot_z)):
            # the same entries (cos, sin of the same angle): libm vs numpy's trigonometry, ~1 ulp
            np.testing.assert_allclose(_principal_matrix(axis, float(a)), ref(float(a)), atol=4 * EPS)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        a = float(rng.uniform(-4, 4))
        # Rodrigues' entries are sums of <= 3 products of numbers <= 1
        np.testing.assert_allclose(_axis_angle_matrix(axis, a), pr.matrix_from_axis_angle(np.r_[axis, a]),
                                   atol=8 * EPS)
        np.testing.assert_allclose(_axis_angle_matrices(axis, np.array([a, -a]))[0], _axis_angle_matrix(axis, a),
                                   atol=8 * EPS)

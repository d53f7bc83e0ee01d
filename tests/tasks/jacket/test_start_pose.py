"""The start-frame right-hand consistency check (fifth session, dev study 8's mislabelled hands)."""

import numpy as np

from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.start_pose import HAND_CONSISTENCY_TOL_M, check_right_hand
from dressbot.tasks.jacket.topview import topview_user

_H, _F, _U = (PARTS.index(n) for n in ("r_hand", "r_forearm", "r_upper_arm"))


def _joints(hand, forearm, upper):
    J = np.full((8, 3), np.nan)
    J[_H], J[_F], J[_U] = hand, forearm, upper
    return J


def test_a_hand_on_the_other_side_is_continued_from_the_arm():
    # dev study 8, level 0.5, start frame: estimates (robot frame) and the true right-hand centre
    J = _joints([0.997, 0.451, -0.159], [0.85, -0.323, -0.167], [0.655, -0.22, 0.063])
    out = check_right_hand(J, "male_50th")
    assert out.replaced and out.hand_forearm_m > 0.7
    size = topview_user("male_50th").size
    d = 0.5 * (size.forearm_length_m + size.hand_length_m)
    v = J[_F] - J[_U]
    np.testing.assert_allclose(out.joints[_H], J[_F] + d * v / np.linalg.norm(v))
    assert np.linalg.norm(out.joints[_H] - [1.004, -0.412, -0.316]) < 0.05  # 2.7 cm from the truth
    np.testing.assert_array_equal(J[_H], [0.997, 0.451, -0.159])  # the input is not changed


def test_a_plausible_hand_is_kept():
    size = topview_user("male_50th").size
    d = 0.5 * (size.forearm_length_m + size.hand_length_m)
    fore, upper = np.array([0.8, -0.3, 0.0]), np.array([0.65, -0.22, 0.06])
    for gap in (d, d + HAND_CONSISTENCY_TOL_M - 1e-6):
        J = _joints(fore + [gap, 0.0, 0.0], fore, upper)
        out = check_right_hand(J, "male_50th")
        assert not out.replaced
        np.testing.assert_array_equal(out.joints, J)
    J = _joints(fore + [d + HAND_CONSISTENCY_TOL_M + 1e-3, 0.0, 0.0], fore, [np.nan] * 3)
    assert not check_right_hand(J, "male_50th").replaced  # no upper arm: nothing to continue from

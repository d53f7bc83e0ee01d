"""Issue 16: the FJ-GMM movement spaces of a user recorded in Motions A-D change with the limitation."""

import numpy as np

from dressbot.perception.part_labels import PARTS
from dressbot.tasks.jacket.motions import MOTIONS, motion_poses
from dressbot.tasks.jacket.topview import topview_user
from dressbot.usermodel.fj_gmm import FigueiredoJainGMM
from dressbot.usermodel.regions import Region, component_regions, region_volume_m3

LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def _hand_model(level, frames_per_motion=150, seed=3):
    body = topview_user(right_limitation=level)
    J = np.concatenate([body.part_centres(motion_poses(m, frames_per_motion, body, np.random.default_rng([seed, i])))
                        for i, m in enumerate(MOTIONS)])
    out = {}
    for part in ("l_hand", "r_hand"):
        g = FigueiredoJainGMM(k_max=10, random_state=seed).fit(J[:, PARTS.index(part)])
        out[part] = {"weights": g.weights_, "means": g.means_, "covariances": g.covariances_,
                     "regions": [r.value for r in component_regions(g.weights_)]}
    return out


def test_right_hand_regions_shrink_monotonically_with_the_limitation():
    models = [_hand_model(lv) for lv in LEVELS]
    vol = [region_volume_m3(m["r_hand"]["weights"], m["r_hand"]["means"], m["r_hand"]["covariances"])
           for m in models]
    easy = [region_volume_m3(m["r_hand"]["weights"], m["r_hand"]["means"], m["r_hand"]["covariances"],
                             Region.WITHOUT_DIFFICULTY) for m in models]
    assert np.all(np.diff(vol) < 0), vol
    # the reaching-without-difficulty region (components with pi_k >= 1/K) shrinks too, but not
    # monotonically: which components pass 1/K is a discrete choice of the fit
    assert easy[-1] < 0.6 * easy[0], easy
    assert vol[-1] < 0.5 * vol[0]
    # the regions move: the highest reaching-without-difficulty component comes down
    top = []
    for m in models:
        mu, reg = np.array(m["r_hand"]["means"]), m["r_hand"]["regions"]
        top.append(max(mu[k, 2] for k, r in enumerate(reg) if r == Region.WITHOUT_DIFFICULTY.value))
    assert np.all(np.diff(top) < 0), top
    # the healthy left hand's model does not depend on the right arm's limitation
    left = [region_volume_m3(m["l_hand"]["weights"], m["l_hand"]["means"], m["l_hand"]["covariances"]) for m in models]
    np.testing.assert_allclose(left, left[0], rtol=1e-9)


def test_region_volume_of_one_component_is_its_ellipsoid():
    cov = np.diag([0.01, 0.04, 0.09])
    v = region_volume_m3([1.0], [[0.0, 0.0, 0.0]], [cov])
    assert np.isclose(v, 4.0 / 3.0 * np.pi * 0.1 * 0.2 * 0.3)
    # two equal components 2 m apart along x: total covariance adds 1 m^2 along x
    v2 = region_volume_m3([0.5, 0.5], [[-1.0, 0, 0], [1.0, 0, 0]], [cov, cov])
    assert np.isclose(v2, 4.0 / 3.0 * np.pi * np.sqrt(1.01 * 0.04 * 0.09))
    assert region_volume_m3([0.5, 0.5], [[-1.0, 0, 0], [1.0, 0, 0]], [cov, cov], Region.WITH_DIFFICULTY) == 0.0

"""The pointing-error decomposition of issue 16 item c (``tasks.shoe.pointing_error``)."""

from __future__ import annotations

from dressbot.tasks.shoe.pointing_error import CELLS, wrong_shoe_cells


def test_algorithm_1_helps_at_the_true_distance_and_the_ray_overshoots() -> None:
    r = wrong_shoe_cells(0, participants=4, gestures=10)
    assert set(CELLS) <= set(r)
    assert all(0.0 <= r[c] <= 1.0 for c in CELLS)
    # Algorithm 1 reduces the azimuth error of every study's participants ...
    assert r["az_alg1_deg"] < r["az_raw_deg"]
    # ... and at the true distance it does not pick the wrong shoe more often than the raw azimuth
    assert r["alg1_true_d"] <= r["raw_az_true_d"] + 0.02
    # the seated pointers' forearm ray meets the plane well beyond the shoe; that distance error, which
    # eq. (9) keeps, is what picks the wrong shoe, with or without the correction
    assert r["distance_ratio"] > 1.5
    assert r["raw"] > 3 * r["raw_az_true_d"] and r["alg1"] > 3 * r["alg1_true_d"]
    # the labelled extension, which corrects the elevation (hence the distance), picks the right shoe more
    # often than either
    assert r["elevation"] < min(r["raw"], r["alg1"])

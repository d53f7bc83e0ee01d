"""Distributions over simulated studies (experiments/over_studies.py), shared by the shoe and jacket."""

import math

import pytest

from dressbot.experiments.over_studies import distribution, distributions, fmt, paired_differences


def test_distribution_is_median_and_central_95_percent_of_defined_values():
    d = distribution([float(x) for x in range(11)] + [math.nan, None, math.inf])
    assert d["median"] == 5.0 and d["n"] == 11
    # numpy's linear percentiles of 0..10: 2.5 % -> 0.025 * 10, 97.5 % -> 0.975 * 10
    assert d["ci95"] == pytest.approx([0.25, 9.75])
    d = distribution([3.0, 1.0, 2.0, 4.0, 5.0])
    assert d["ci95"] == pytest.approx([1.1, 4.9])  # 1 + 0.025 * 4, 1 + 0.975 * 4
    assert distribution([]) == {"median": None, "ci95": None, "n": 0}
    assert distribution([None, math.nan])["median"] is None


def test_distributions_over_study_dicts_count_missing_keys_as_undefined():
    out = distributions([{"a": 1.0, "b": None}, {"a": 3.0, "b": 2.0}, {"a": 2.0}])
    assert out["a"]["median"] == 2.0 and out["a"]["n"] == 3
    assert out["b"]["median"] == 2.0 and out["b"]["n"] == 1


def test_paired_differences_use_studies_with_both_conditions():
    per = [{"x": {"k": 1.0}, "y": {"k": 0.5}}, {"x": {"k": 2.0}, "y": {"k": 0.0}}, {"x": {"k": 9.0}}]
    d = paired_differences(per, "x", "y", ["k"])["k"]
    assert d["n"] == 2 and d["median"] == pytest.approx(1.25)  # differences 0.5 and 2.0


def test_fmt():
    d = distribution([0.1, 0.2, 0.3])
    assert fmt(d, 100.0, 1, " %") == "20.0 % [10.5 %, 29.5 %]"
    assert fmt(d, digits=3, show_n=True) == "0.200 [0.105, 0.295] (n=3)"
    assert fmt(distribution([])) == "-"

"""``build_section("tiny")``: the report section and the bench JSON have the documented shape."""

from __future__ import annotations

import json

import pytest

from dressbot.tasks.tshirt.report import build_section


@pytest.mark.slow
def test_tiny_section(tmp_path):
    sec = build_section("tiny", tmp_path, progress=False)
    assert sec.key == "tshirt"
    f6 = sec.summary["fig6"]
    assert f6["trials_per_angle"] == 2 and 0.0 in f6["angles_deg"]
    assert len(f6["success_rate"]) == len(f6["angles_deg"])
    assert f6["success_rate"][f6["angles_deg"].index(0.0)] == 1.0
    assert "auc" in sec.summary["detector"] and "median_delay_s" in sec.summary["detector"]
    assert (tmp_path / "summary.json").exists() and (tmp_path / "fig6.png").exists()
    assert (tmp_path / "comparison.md").exists() and (tmp_path / "trials.csv").exists()
    assert sec.rows and all(r.paper for r in sec.rows)
    # tiny's world trials (0 and +-10 deg) all succeed: the AUC is undefined and must be null, not NaN
    json.dumps(sec.summary, allow_nan=False)
    json.loads((tmp_path / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON {c}"))
    assert sec.parameters["perception"]["max_tracking_error_m"] < 0.05  # Baxter tracked the plan

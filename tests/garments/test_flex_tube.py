"""Flex cloth reference of the glove finger: outcomes, divergence detection, the compliance fit (small meshes)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dressbot.cli.main import main
from dressbot.core.errors import InputError
from dressbot.garments.fitted import load_glove_fit
from dressbot.garments.flex.calibrate import calibrate_glove, entry_threshold, friction_ratios
from dressbot.garments.flex.compare import compare_glove_entry, reduced_order_outcome
from dressbot.garments.flex.tube import FingerSpec, FlexMaterial, FlexTube, drag_along_finger, pull_onto_tip

#: a coarse tube: 12 x 4 vertices, enough for the rim to wrap a finger, ~10x cheaper than the default
SMALL = FlexTube(radius_m=0.0108, length_m=0.03, n_around=12, n_along=4)
FINGER = FingerSpec()
CLOTH = FlexMaterial()


def test_mesh_topology() -> None:
    t = FlexTube(n_around=8, n_along=3)
    tri = t.triangles()
    assert tri.shape == (2 * 8 * 2, 3) and tri.max() == t.n_vertices - 1
    v = t.vertices_local()
    np.testing.assert_allclose(np.hypot(v[:, 0], v[:, 1]), t.radius_m)
    assert set(t.grasp_vertices()) == {7, 0, 1, 3, 4, 5}
    with pytest.raises(InputError, match="even n_around"):
        FlexTube(n_around=7)
    with pytest.raises(InputError, match="friction"):
        FlexMaterial(friction=float("nan"))


def test_a_centred_opening_enters_and_one_beside_the_finger_slides_off() -> None:
    centred = pull_onto_tip(SMALL, CLOTH, FINGER, lateral_m=0.0)
    beside = pull_onto_tip(SMALL, CLOTH, FINGER, lateral_m=SMALL.radius_m + FINGER.radius_m + 0.002)
    assert centred.outcome == "entered"
    assert centred.rim_depth_m > 0.01  # pulled 30 mm from 6 mm above the tip: ~24 mm down the finger
    assert beside.outcome == "slid_off"
    assert math.isfinite(centred.force_p95_n) and math.isfinite(beside.force_p95_n)


def test_divergence_is_detected_and_named() -> None:
    # a body load 40x gravity on a soft mesh: the edges tear apart within a few steps
    run = drag_along_finger(SMALL, FlexMaterial(edge_timeconst_s=0.2), FINGER, load_m_s2=400.0)
    assert run.diverged.startswith("step ") and "stretched" in run.diverged
    assert math.isnan(run.ratio)
    stable = drag_along_finger(SMALL, CLOTH, FINGER, load_m_s2=10.0)
    assert stable.diverged == "" and stable.normal_force_n > 0


def test_entry_threshold_brackets_the_outcome_change_and_grows_with_the_opening() -> None:
    wide = FlexTube(radius_m=0.0135, length_m=0.03, n_around=12, n_along=4)
    small = entry_threshold(SMALL, CLOTH, FINGER, iterations=3)
    big = entry_threshold(wide, CLOTH, FINGER, iterations=3)
    for s, tube in ((small, SMALL), (big, wide)):
        outcome = {off: o for off, o, _ in s.runs}
        assert outcome[s.entered_m] == "entered"
        # the upper end is a run that did not enter, or the search's start r + rho (never run)
        assert outcome.get(s.not_entered_m, "not run") != "entered"
        # three bisections of [0, r + rho]: the bracket is an eighth of it
        assert s.residual_m == pytest.approx((tube.radius_m + FINGER.radius_m) / 16, rel=1e-9)
    # a wider opening (13.5 vs 10.8 mm over the same 9.5 mm finger) still enters further off axis
    assert big.threshold_m > small.entered_m


@pytest.mark.parametrize("mu", [0.2, 0.45])
def test_friction_calibration_recovers_the_coefficient_the_flex_run_was_given(mu: float) -> None:
    run = friction_ratios(SMALL, FlexMaterial(friction=mu), FingerSpec(friction=mu), loads_m_s2=(10.0,))[0]
    assert run.diverged == ""
    # the whole light tube slides: Coulomb's ratio within 10 % (measured 0.206 and 0.446 on this mesh)
    assert run.ratio == pytest.approx(mu, rel=0.1)


def test_calibration_subtracts_the_rigid_clearance() -> None:
    cal = calibrate_glove(tube=SMALL, tilts_deg=(0.0,), iterations=2)
    s = cal.searches[0]
    inner = SMALL.radius_m - 0.5 * CLOTH.thickness_m
    assert cal.opening_compliance_m == pytest.approx(s["threshold_m"] - (inner - FINGER.radius_m), abs=1e-6)
    assert cal.version == 1 and cal.diverged == 0
    # the catching band: where the rim stops catching less where it stops entering (never negative)
    assert cal.opening_catch_band_m == pytest.approx(max(0.0, s["catch_threshold_m"] - s["threshold_m"]), abs=1e-6)
    outcome = {off: o for off, o, _ in s["runs"]}
    assert all(o != "slid_off" for off, o in outcome.items() if off < s["catch_threshold_m"] - s["catch_residual_m"])
    assert cal.friction_coefficient == pytest.approx(cal.friction_runs[0]["ratio"], abs=1e-4)


def test_cli_rejects_unknown_garments_and_writes_the_parameter_file(tmp_path, capsys) -> None:
    assert main(["garments", "calibrate", "--garment", "sock"]) != 0
    assert "not one of glove" in capsys.readouterr().err
    out = tmp_path / "p.toml"
    assert main(["garments", "calibrate", "--tilts", "0", "--iterations", "1", "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["version"] == 1 and len(printed["searches"]) == 1
    # the file is the versioned parameter file the reduced-order glove loads (GloveParams' defaults)
    fit = load_glove_fit(out)
    assert fit.opening_compliance_m.value == printed["opening_compliance_m"]
    assert fit.opening_catch_band_m.value == printed["opening_catch_band_m"]
    assert fit.friction_coefficient.value == printed["friction_coefficient"]
    assert fit.opening_compliance_m.hand_set == 0.003 and fit.friction_coefficient.hand_set == 0.45
    assert fit.provenance.command == "dressbot garments calibrate --garment glove --tilts 0 --iterations 1"
    assert fit.provenance.mesh == "16 x 8 (128 vertices)"


def test_reduced_order_outcome_follows_the_rule_and_the_rim_geometry() -> None:
    r, c, b = 0.00998, 0.0049, 0.0016  # 1.05 x the 9.5 mm finger; the fitted compliance and catching band
    assert reduced_order_outcome(0.0, 0.0, r, FINGER, c, b) == "entered"
    # within r + c - rho of the axis it enters, just beyond it the rim catches on the tip
    assert reduced_order_outcome(r + c - FINGER.radius_m - 1e-4, 0.0, r, FINGER, c, b) == "entered"
    assert reduced_order_outcome(r + c - FINGER.radius_m + 1e-4, 0.0, r, FINGER, c, b) == "caught"
    # tilted so far that the projected opening (r + c) cos a is narrower than the finger: it does not enter
    assert reduced_order_outcome(0.0, math.radians(52.0), r, FINGER, c, b) == "caught"
    # beyond the catching band the tip pushes the rim aside: slid off, long before r + c + rho
    assert reduced_order_outcome(r + c + b - FINGER.radius_m + 1e-4, 0.0, r, FINGER, c, b) == "slid_off"
    assert reduced_order_outcome(r + c + FINGER.radius_m + 1e-4, 0.0, r, FINGER, c, b) == "slid_off"


def test_comparison_counts_every_sample_once() -> None:
    cmp = compare_glove_entry(3, seed=4, lateral_sigma_m=0.012, tilt_max_deg=25.0, compliance_m=0.0049,
                              catch_band_m=0.0016, tube=SMALL)
    m = cmp.matrix()
    assert sum(sum(row.values()) for row in m.values()) == 3
    diag = sum(m[o][o] for o in m)
    assert cmp.agreement == pytest.approx(diag / 3)
    assert sum(int(d["n"]) for d in cmp.disagreements().values()) == 3 - diag
    again = compare_glove_entry(3, seed=4, lateral_sigma_m=0.012, tilt_max_deg=25.0, compliance_m=0.0049,
                              catch_band_m=0.0016, tube=SMALL)
    assert again.samples == cmp.samples  # deterministic by seed

"""The versioned parameter file of flex-fitted glove constants: what the reduced-order glove loads."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from dressbot.core.errors import ConfigError, DressbotError
from dressbot.garments.fitted import FIT_FILE_VERSION, glove_fit_toml, load_glove_fit, write_glove_fit
from dressbot.garments.glove import GloveParams


def test_glove_defaults_are_the_shipped_fit_and_record_the_hand_set_values() -> None:
    fit = load_glove_fit()
    p = GloveParams()
    assert fit.version == FIT_FILE_VERSION
    assert p.opening_compliance_m == fit.opening_compliance_m.value
    assert p.opening_catch_band_m == fit.opening_catch_band_m.value
    assert p.friction_coefficient == fit.friction_coefficient.value
    # the values issue 12 set by hand, which the fit replaced
    assert (fit.opening_compliance_m.hand_set, fit.friction_coefficient.hand_set) == (0.003, 0.45)
    assert fit.provenance.command.startswith("dressbot garments calibrate")


def test_a_written_file_reads_back_equal(tmp_path: Path) -> None:
    fit = load_glove_fit()
    changed = replace(fit, opening_catch_band_m=replace(fit.opening_catch_band_m, value=0.00123))
    write_glove_fit(tmp_path / "sub" / "fit.toml", changed, "a header\nof two lines")
    text = (tmp_path / "sub" / "fit.toml").read_text()
    assert text.startswith("# a header\n# of two lines\nversion = 1\n")
    assert load_glove_fit(tmp_path / "sub" / "fit.toml") == changed


def _bad(tmp_path: Path, old: str, new: str) -> str:
    text = glove_fit_toml(load_glove_fit())
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError) as err:
        load_glove_fit(p)
    msg = str(err.value)
    assert isinstance(err.value, DressbotError) and "\n" not in msg and msg.startswith(f"{p}: ")
    return msg


def test_a_malformed_file_is_rejected_in_one_line_naming_file_and_field(tmp_path: Path) -> None:
    v = load_glove_fit().opening_compliance_m.value
    assert "opening_compliance_m.value: expected a number" in _bad(tmp_path, f"value = {v!r}", 'value = "5 mm"')
    assert "opening_compliance_m.valeu: unknown field" in _bad(tmp_path, f"value = {v!r}", f"valeu = {v!r}")
    msg = _bad(tmp_path, "[friction_coefficient]\nvalue = ", "[friction_coefficient]\nvalue = -")
    assert "friction_coefficient.value: expected a finite value in [0, 2.0]" in msg
    assert "not valid TOML" in _bad(tmp_path, "[provenance]", "[provenance")
    assert "opening_catch_band_m" in _bad(tmp_path, "[opening_catch_band_m]", "[unused]")


def test_a_newer_version_is_rejected_with_both_versions_named(tmp_path: Path) -> None:
    msg = _bad(tmp_path, "version = 1\n", "version = 2\n")
    assert "version: 2 is newer than this dressbot reads (1)" in msg

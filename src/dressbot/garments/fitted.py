"""Reduced-order garment constants fitted to flex cloth: the versioned parameter file the models load.

``dressbot garments calibrate`` (:mod:`dressbot.garments.flex.calibrate`) measures constants of the
reduced-order glove finger in MuJoCo flex cloth and writes them, each with its fit residual and the
hand-set value it replaces, to a TOML file of this form (``version = 1``)::

    version = 1
    [provenance]            # how the values were made
    command = "dressbot garments calibrate --garment glove --tilts 0,15,30"
    mesh = "16 x 8 (128 vertices)"
    date = "2026-12-22"
    dressbot_version = "..."
    mujoco_version = "..."
    [opening_compliance_m]  # one table per fitted constant
    value = 0.00491
    residual = 0.00032
    hand_set = 0.003

The package ships one such file (``garments/data/glove_fitted_v1.toml``); :class:`GloveParams
<dressbot.garments.glove.GloveParams>` takes its defaults from it. A malformed file, or one of a newer
version than this code reads, raises a one-line :class:`~dressbot.core.errors.ConfigError` naming the
file and the field.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path

from dressbot.core.config import load_config
from dressbot.core.errors import ConfigError, InputError

#: the parameter-file version this code reads and writes
FIT_FILE_VERSION = 1
#: the glove fit shipped in the package (``dressbot/garments/data/``)
SHIPPED_GLOVE_FIT = "glove_fitted_v1.toml"
#: largest plausible value of each fitted constant (its ``GloveParams`` range)
_LIMITS = {"opening_compliance_m": 0.05, "opening_catch_band_m": 0.05, "friction_coefficient": 2.0}


@dataclass(frozen=True)
class FittedConstant:
    """One fitted constant: its value, the fit residual (same unit) and the hand-set value it replaces."""

    value: float
    residual: float
    hand_set: float


@dataclass(frozen=True)
class FitProvenance:
    """How a parameter file was made."""

    command: str
    mesh: str
    date: str
    dressbot_version: str
    mujoco_version: str


@dataclass(frozen=True)
class GloveFit:
    """The glove finger's constants fitted to flex cloth (``docs/cloth.md``).

    Attributes:
        opening_compliance_m: ``GloveParams.opening_compliance_m`` (entry threshold at tilt 0 less ``r - rho``).
        opening_catch_band_m: ``GloveParams.opening_catch_band_m`` (how much further off axis a rim that
            does not enter still catches on the tip).
        friction_coefficient: ``GloveParams.friction_coefficient`` (axial / normal force of the tube
            sliding along the finger at the lightest load); residual: spread over the heavier loads.
    """

    version: int
    provenance: FitProvenance
    opening_compliance_m: FittedConstant
    opening_catch_band_m: FittedConstant
    friction_coefficient: FittedConstant

    def validate(self) -> None:
        if self.version != FIT_FILE_VERSION:  # older versions do not exist; newer are caught before
            raise InputError(f"version: expected {FIT_FILE_VERSION}, got {self.version}")
        for name, limit in _LIMITS.items():
            const = getattr(self, name)
            for f in fields(const):
                v = getattr(const, f.name)
                hi = limit if f.name != "residual" else math.inf
                if not (math.isfinite(v) and 0.0 <= v <= hi):
                    raise InputError(f"{name}.{f.name}: expected a finite value in [0, {hi}], got {v!r}")


def load_glove_fit(path: str | Path | None = None) -> GloveFit:
    """Read a glove parameter file (default: the one shipped in the package).

    Raises:
        ConfigError: unreadable or not TOML, a missing/unknown field, a value of the wrong type or out of
            range, or a ``version`` newer than :data:`FIT_FILE_VERSION`; one line naming file and field.
    """
    if path is None:
        shipped = resources.files("dressbot.garments").joinpath("data", SHIPPED_GLOVE_FIT)
        with resources.as_file(shipped) as p:
            return _load(p)
    return _load(Path(path))


def _load(p: Path) -> GloveFit:
    try:
        version = tomllib.loads(p.read_text(encoding="utf-8")).get("version")
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        version = None  # load_config reports it
    if isinstance(version, int) and not isinstance(version, bool) and version > FIT_FILE_VERSION:
        raise ConfigError(f"{p}: version: {version} is newer than this dressbot reads ({FIT_FILE_VERSION})",
                          hint="update dressbot, or re-run `dressbot garments calibrate` to write this version")
    fit = load_config(GloveFit, p)
    return fit


def _toml_value(v: object) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    raise TypeError(f"no TOML form for {v!r}")


def glove_fit_toml(fit: GloveFit, header: str = "") -> str:
    """The parameter file's text (``header``: comment lines put at the top)."""
    fit.validate()
    lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []
    lines.append(f"version = {fit.version}")
    for f in fields(fit):
        if f.name == "version":
            continue
        lines += ["", f"[{f.name}]"]
        table = getattr(fit, f.name)
        lines += [f"{g.name} = {_toml_value(getattr(table, g.name))}" for g in fields(table)]
    return "\n".join(lines) + "\n"


def write_glove_fit(path: str | Path, fit: GloveFit, header: str = "") -> None:
    """Write ``fit`` as a parameter file (parents created)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(glove_fit_toml(fit, header), encoding="utf-8")


__all__ = ["FIT_FILE_VERSION", "FitProvenance", "FittedConstant", "GloveFit", "SHIPPED_GLOVE_FIT", "glove_fit_toml",
           "load_glove_fit", "write_glove_fit"]

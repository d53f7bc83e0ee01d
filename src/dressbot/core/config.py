"""Typed configuration: frozen dataclasses with defaults from the papers, loadable from TOML.

``load_config(ScenarioConfig, "scene.toml")`` or ``config_from_dict(ScenarioConfig, {...})`` build a
config; an unknown field or a value of the wrong type raises :class:`ConfigError` naming the dotted
field path, e.g. ``scenario.camera.widht: unknown field; valid fields: fovy_deg, height, width``.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

from dressbot.core.errors import ConfigError, InputError

T = TypeVar("T")


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = get_origin(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if isinstance(value, tp):
            return value
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table of fields, got {type(value).__name__}")
        return config_from_dict(tp, value, path)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _convert(a, value, path)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(errors[0] if len(errors) == 1 else f"{path}: {value!r} matches none of {args}")
    if origin is Literal:
        choices = get_args(tp)
        if value not in choices:
            raise ConfigError(f"{path}: {value!r} is not one of {', '.join(map(repr, choices))}")
        return value
    if origin in (tuple,):
        args = get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{path}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"{path}: expected {len(args)} values, got {len(value)}")
        return tuple(_convert(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if origin in (list,):
        (arg,) = get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        return [_convert(arg, v, f"{path}[{i}]") for i, v in enumerate(value)]
    if origin in (dict,):
        kt, vt = get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table, got {type(value).__name__}")
        return {_convert(kt, k, path): _convert(vt, v, f"{path}.{k}") for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if value != value:  # NaN is never a valid parameter (an infinite limit may be)
            raise ConfigError(f"{path}: expected a number, got nan")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    return value


def config_from_dict(cls: type[T], data: dict[str, Any], path: str = "") -> T:
    """Build the dataclass ``cls`` from a (nested) dict, validating every field.

    Args:
        cls: a dataclass type whose fields all have defaults (or are given in ``data``).
        data: field values; nested dataclasses take nested dicts.
        path: dotted prefix used in error messages.

    Raises:
        ConfigError: unknown field, missing required field or a value of the wrong type.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    prefix = f"{path}." if path else ""
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in fields:
            shown = key if isinstance(key, str) and key.isprintable() and key.strip() == key and key else repr(key)
            raise ConfigError(
                f"{prefix}{shown}: unknown field; valid fields: {', '.join(sorted(fields))}",
                hint=f"check the spelling of {shown!r} in the {cls.__name__} section",
            )
        kwargs[key] = _convert(hints[key], value, f"{prefix}{key}")
    try:
        obj = cls(**kwargs)
    except TypeError as exc:
        raise ConfigError(f"{path or cls.__name__}: {exc}") from None
    validate = getattr(obj, "validate", None)
    if callable(validate):
        validate()
    return typing.cast(T, obj)


def config_to_dict(obj: Any) -> dict[str, Any]:
    """A dataclass config as a plain dict (tuples become lists), suitable for JSON/TOML."""

    def conv(v: Any) -> Any:
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, tuple | list):
            return [conv(x) for x in v]
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        return v

    out = conv(obj)
    assert isinstance(out, dict)
    return out


def load_config(cls: type[T], path: str | Path, section: str | None = None) -> T:
    """Load a dataclass config from a TOML file (optionally one top-level ``section`` of it).

    Raises:
        ConfigError: the file is missing or unreadable, is not UTF-8 TOML, or has a bad field; the
            message starts with the file name and names the dotted field.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such configuration file") from None
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read the configuration file ({exc.strerror or exc})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML ({str(exc).splitlines()[0]})") from None
    if section is not None:
        if section not in data:
            raise ConfigError(f"{p}: no [{section}] section; found {', '.join(sorted(data)) or 'none'}")
        data = data[section]
        if not isinstance(data, dict):
            raise ConfigError(f"{p}: {section}: expected a table, got {type(data).__name__}")
    try:
        return config_from_dict(cls, data, section or "")
    except InputError as exc:  # ConfigError, or an InputError of a config's validate()
        raise ConfigError(f"{p}: {exc}", hint=exc.hint) from None

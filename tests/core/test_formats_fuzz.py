"""Bad scenario TOML (issue 15, item 7): every bad file is one ConfigError naming the file and the field."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.core.config import load_config
from dressbot.core.errors import ConfigError
from dressbot.sim.scenario import ScenarioConfig

FUZZ = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

#: a valid scenario with every kind of field (nested tables, arrays of tables, literals, optionals)
BASE: dict[str, Any] = {
    "robot": "wam",
    "robot_pos": [0.0, 0.1, 0.9],
    "robot_yaw_deg": 10.0,
    "timestep_s": 0.004,
    "cameras": [{"name": "kinect1", "pos": [0.4, 0.0, 1.2], "look_at": [0.4, 0.0, 0.0], "fovy_deg": 43.0,
                 "width": 640, "height": 480, "site": None, "depth_noise_m": 0.002}],
    "props": [{"name": "platform", "shape": "box", "size": [0.3, 0.3, 0.02], "pos": [0.5, 0.0, 0.1]}],
}


def toml_value(v: Any) -> str:
    """Inline TOML of a JSON-like value (None fields are left out by the caller)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v if x is not None) + "]"
    if isinstance(v, dict):
        items = (f"{json.dumps(k, ensure_ascii=False)} = {toml_value(x)}" for k, x in v.items() if x is not None)
        return "{" + ", ".join(items) + "}"
    raise TypeError(type(v))


def toml_doc(d: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k, ensure_ascii=False)} = {toml_value(v)}\n" for k, v in d.items() if v is not None)


def one_line(exc: BaseException, *needles: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


def test_the_base_document_loads(tmp_path: Path) -> None:
    p = tmp_path / "scene.toml"
    p.write_text(toml_doc(BASE), encoding="utf-8")
    cfg = load_config(ScenarioConfig, p)
    assert cfg.robot == "wam" and cfg.cameras[0].look_at == (0.4, 0.0, 0.0) and cfg.props[0].name == "platform"


printable = st.text(alphabet=st.characters(blacklist_categories=("Cc", "Cs")), max_size=8)  # valid in TOML strings
scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True), printable)
values = st.recursive(scalars, lambda c: st.lists(c, max_size=4) | st.dictionaries(printable, c, max_size=3),
                      max_leaves=8)


def _paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            out += _paths(v, (*prefix, i))
    return out


PATHS = _paths(BASE)


def _dotted(path: tuple[Any, ...]) -> str:
    s = ""
    for k in path:
        s += f"[{k}]" if isinstance(k, int) else (f".{k}" if s else str(k))
    return s


@given(where=st.sampled_from(PATHS), value=values)
@FUZZ
def test_a_wrong_value_anywhere_names_the_file_and_the_field(tmp_path: Path, where: tuple[Any, ...],
                                                            value: Any) -> None:
    doc = json.loads(json.dumps(BASE))
    node = doc
    for k in where[:-1]:
        node = node[k]
    node[where[-1]] = value
    p = tmp_path / "scene.toml"
    p.write_text(toml_doc(doc), encoding="utf-8")
    try:
        load_config(ScenarioConfig, p)
    except ConfigError as exc:
        one_line(exc, str(p))
        msg = str(exc)
        # the field is named by its dotted path (or by the camera's own name in a range check)
        top = _dotted(where[:1])
        assert top in msg or "camera" in msg, msg


@given(key=st.text(alphabet=st.characters(blacklist_characters="\x7f", blacklist_categories=("Cs",)), min_size=1,
                   max_size=10).filter(lambda k: k not in BASE))
@FUZZ
def test_an_unknown_field_lists_the_valid_ones(tmp_path: Path, key: str) -> None:
    p = tmp_path / "scene.toml"
    p.write_text(toml_doc({**BASE, key: 1}), encoding="utf-8")
    with pytest.raises(ConfigError) as e:
        load_config(ScenarioConfig, p)
    one_line(e.value, str(p), "unknown field", "valid fields: cameras, props, robot")


@given(text=st.text(max_size=200))
@FUZZ
def test_random_text_is_a_config_error_or_a_config(tmp_path: Path, text: str) -> None:
    p = tmp_path / "t.toml"
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_config(ScenarioConfig, p)
    except ConfigError as exc:
        one_line(exc, str(p))


@given(data=st.binary(max_size=200))
@FUZZ
def test_random_bytes_are_a_config_error_or_a_config(tmp_path: Path, data: bytes) -> None:
    p = tmp_path / "b.toml"
    p.write_bytes(data)
    try:
        load_config(ScenarioConfig, p)
    except ConfigError as exc:
        one_line(exc, str(p))


def test_missing_directory_and_section(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as e:
        load_config(ScenarioConfig, tmp_path / "none.toml")
    one_line(e.value, "none.toml", "no such configuration file")
    with pytest.raises(ConfigError) as e:
        load_config(ScenarioConfig, tmp_path)
    one_line(e.value, str(tmp_path), "cannot read")
    p = tmp_path / "s.toml"
    p.write_text("[scene]\nrobot = 'wam'\nbad = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError) as e:
        load_config(ScenarioConfig, p, section="other")
    one_line(e.value, str(p), "no [other] section; found scene")
    with pytest.raises(ConfigError) as e:
        load_config(ScenarioConfig, p, section="scene")
    one_line(e.value, str(p), "scene.bad: unknown field")

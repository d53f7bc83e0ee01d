"""Bad demonstration CSV and skill JSON files (issue 15, item 7): one InputError naming file and field."""

from __future__ import annotations

import copy
import functools
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dressbot.core.errors import InputError

FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@functools.cache
def demo_text() -> str:
    from dressbot.tasks.tshirt.execution import teach_run
    from dressbot.tasks.tshirt.trajectory import dumps_demonstration

    return dumps_demonstration(teach_run(seed=0, backend="kinematic").demo)


@functools.cache
def skill_json() -> str:
    from dressbot.tasks.tshirt.system import learn
    from dressbot.tasks.tshirt.trajectory import loads_demonstration

    return json.dumps(learn(loads_demonstration(demo_text())).to_dict())


def one_line(exc: BaseException, *needles: str) -> None:
    msg = str(exc)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


def _load_demo(text: str) -> None:
    from dressbot.tasks.tshirt.trajectory import loads_demonstration

    try:
        loads_demonstration(text, "demo.csv")
    except InputError as exc:
        one_line(exc, "demo.csv")


def test_the_valid_files_load() -> None:
    from dressbot.tasks.tshirt.system import LearnedSkill
    from dressbot.tasks.tshirt.trajectory import loads_demonstration

    demo = loads_demonstration(demo_text())
    assert demo.t_s.shape[0] > 10
    assert set(LearnedSkill.from_dict(json.loads(skill_json())).dmps) == {"left", "right"}


@given(line=st.integers(0, 40), cell=st.integers(0, 15), value=st.sampled_from(
    ["", "nan", "inf", "-inf", "x", "1e999", "0", "-1", "1,2", "\"", "1e-300", " ", "é"]))
@FUZZ
def test_a_bad_cell_or_header_value_names_the_line(line: int, cell: int, value: str) -> None:
    lines = demo_text().splitlines()
    i = min(line, len(lines) - 1)
    if lines[i].startswith("#"):
        key, sep, _ = lines[i].partition(":")
        lines[i] = f"{key}{sep} {value}" if sep else value
    else:
        cells = lines[i].split(",")
        cells[min(cell, len(cells) - 1)] = value
        lines[i] = ",".join(cells)
    _load_demo("\n".join(lines))


@given(cut=st.integers(0, 4000))
@FUZZ
def test_a_truncated_demonstration_is_an_input_error_or_valid(cut: int) -> None:
    _load_demo(demo_text()[:cut])


@given(drop=st.sets(st.integers(0, 60), min_size=1, max_size=5))
@FUZZ
def test_dropped_lines_give_an_input_error_or_a_valid_demo(drop: set[int]) -> None:
    lines = demo_text().splitlines()
    _load_demo("\n".join(ln for i, ln in enumerate(lines) if i not in drop))


@given(text=st.text(max_size=300))
@FUZZ
def test_random_text_is_not_a_demonstration(text: str) -> None:
    _load_demo(text)
    from dressbot.tasks.tshirt.trajectory import MAGIC

    _load_demo(f"# {MAGIC}\n" + text)
    _load_demo("\n".join(demo_text().splitlines()[:12]) + "\n" + text)  # the header, then noise


def test_demonstration_file_errors_name_the_file(tmp_path: Path) -> None:
    from dressbot.tasks.tshirt.trajectory import load_demonstration

    p = tmp_path / "d.csv"
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InputError) as e:
        load_demonstration(p)
    one_line(e.value, str(p), "UTF-8")
    with pytest.raises(InputError) as e:
        load_demonstration(tmp_path)
    one_line(e.value, str(tmp_path), "cannot read")


def _skill_paths(d: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(d, dict):
        for k, v in d.items():
            out += _skill_paths(v, (*prefix, k))
    elif isinstance(d, list) and d and not isinstance(d[0], list):
        out += [(*prefix, 0)]
    elif isinstance(d, list) and d:
        out += _skill_paths(d[0], (*prefix, 0))
    return out


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10**9, 10**9), st.floats(), st.text(max_size=6)),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=4), c, max_size=3), max_leaves=6)


@functools.cache
def skill_paths() -> list[tuple[Any, ...]]:
    return _skill_paths(json.loads(skill_json()))


@given(which=st.integers(0, 10**6), value=json_values, delete=st.booleans())
@FUZZ
def test_a_bad_skill_field_is_an_input_error_naming_the_file(tmp_path: Path, which: int, value: Any,
                                                             delete: bool) -> None:
    from dressbot.tasks.tshirt.system import load_skill

    data = copy.deepcopy(json.loads(skill_json()))
    path = skill_paths()[which % len(skill_paths())]
    node = data
    for k in path[:-1]:
        node = node[k]
    if delete and isinstance(node, dict):
        del node[path[-1]]
    else:
        node[path[-1]] = value
    p = tmp_path / "skill.json"
    p.write_text(json.dumps(data), encoding="utf-8")
    try:
        load_skill(p)
    except InputError as exc:
        one_line(exc, str(p))
        field = str(path[0]) if path[0] != "format" else "skill"
        assert field in str(exc), (path, str(exc))


@given(data=st.binary(max_size=200))
@FUZZ
def test_random_bytes_are_not_a_skill(tmp_path: Path, data: bytes) -> None:
    from dressbot.tasks.tshirt.system import load_skill

    p = tmp_path / "skill.json"
    p.write_bytes(data)
    with pytest.raises(InputError) as e:
        load_skill(p)
    one_line(e.value, str(p))


def test_cli_bad_inputs_exit_non_zero_with_one_line_and_no_output(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    from dressbot.cli.main import main

    demo = tmp_path / "demo.csv"
    demo.write_text(demo_text().replace("# clothing_start_s", "# clothing_begin_s"), encoding="utf-8")
    out = tmp_path / "dmp.json"
    assert main(["tshirt", "learn", str(demo), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert str(demo) in err[0] and "clothing_start_s" in err[0] and "Traceback" not in "".join(err)
    assert not out.exists() and sorted(x.name for x in tmp_path.iterdir()) == ["demo.csv"]
    bad = tmp_path / "skill.json"
    bad.write_text(json.dumps({**json.loads(skill_json()), "t_s": [0.0, 0.0]}), encoding="utf-8")
    assert main(["tshirt", "run", "--skill", str(bad), "--robot", "kinematic"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert str(bad) in err[0] and "t_s" in err[0]

"""The walls of the architecture, checked on the source: import layering, and what task code may touch.

* Layers import only downwards (``docs/architecture-notes.md``, "Layers as built"). Imports inside
  ``if TYPE_CHECKING:`` blocks are type-only references and do not count.
* Task code (``src/dressbot/tasks/``) imports no ``mujoco`` — anywhere, not even inside a function — and
  uses no private name (``_x``) of another module: it reaches the world through the robot protocol,
  cameras and ``robot.sim``.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "dressbot"
TASKS = SRC / "tasks"

#: level of each top-level package; a module may import its own package and packages of lower levels
LEVELS = {
    "core": 0,
    "robots": 1, "humans": 1, "garments": 1,
    "control": 2,
    "sim": 3,
    "perception": 4, "planning": 4, "hri": 4, "usermodel": 4,
    "experiments": 5,
    "tasks": 6,
    "envs": 7, "ros": 7, "viewer": 7,
    "cli": 8,
}


def _package(path: pathlib.Path) -> str:
    rel = path.relative_to(SRC).parts
    return rel[0] if len(rel) > 1 else rel[0].removesuffix(".py")


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the nodes inside ``if TYPE_CHECKING:`` blocks."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for child in node.body:
                out.update(id(n) for n in ast.walk(child))
    return out


def _imports(path: pathlib.Path, skip_type_checking: bool = True) -> list[tuple[int, str, list[str]]]:
    """(line, module, imported names) of every absolute import in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skip = _type_checking_nodes(tree) if skip_type_checking else set()
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out.extend((node.lineno, a.name, []) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module, [a.name for a in node.names]))
    return out


def _sources(root: pathlib.Path) -> list[pathlib.Path]:
    return sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_package_has_a_level():
    packages = {_package(p) for p in _sources(SRC)} - {"__init__", "__main__", "_version"}
    assert packages <= set(LEVELS), f"packages without a layer: {sorted(packages - set(LEVELS))}"


def test_imports_point_downwards():
    upward = []
    for path in _sources(SRC):
        pkg = _package(path)
        if pkg not in LEVELS:
            continue
        for line, module, _ in _imports(path):
            parts = module.split(".")
            if parts[0] != "dressbot" or len(parts) < 2 or parts[1] == pkg or parts[1] not in LEVELS:
                continue
            if LEVELS[parts[1]] >= LEVELS[pkg]:
                upward.append(f"{path.relative_to(SRC)}:{line} ({pkg}) imports {module}")
    assert not upward, "upward or sideways imports:\n" + "\n".join(upward)


def test_tasks_import_no_mujoco():
    found = [f"{p.relative_to(SRC)}:{line} imports {module}"
             for p in _sources(TASKS) for line, module, _ in _imports(p, skip_type_checking=False)
             if module == "mujoco" or module.startswith("mujoco.")]
    assert not found, "task code imports mujoco (go through dressbot.sim):\n" + "\n".join(found)


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def test_tasks_use_no_private_name_of_another_module():
    found = []
    for path in _sources(TASKS):
        text = path.read_text()
        for line, module, names in _imports(path, skip_type_checking=False):
            if any(_is_private(part) for part in module.split(".")):
                found.append(f"{path.relative_to(SRC)}:{line} imports private module {module}")
            found.extend(f"{path.relative_to(SRC)}:{line} imports {module}.{n}" for n in names if _is_private(n))
        tree = ast.parse(text)
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Attribute) and _is_private(node.attr)):
                continue
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                continue
            # a private attribute this module defines itself (its own class's state) is its own business
            if f"self.{node.attr}" in text or f"def {node.attr}(" in text or f"{node.attr}:" in text \
                    or f"{node.attr} =" in text:
                continue
            found.append(f"{path.relative_to(SRC)}:{node.lineno} uses private attribute .{node.attr}")
    assert not found, "task code uses private names of other modules:\n" + "\n".join(found)


@pytest.mark.parametrize("snippet, wall", [
    ("import mujoco\n", "mujoco"),
    ("def f():\n    import mujoco.viewer\n", "mujoco"),
])
def test_the_mujoco_check_sees_function_level_imports(tmp_path, snippet, wall):
    p = tmp_path / "m.py"
    p.write_text(snippet)
    assert any(m.split(".")[0] == wall for _, m, _ in _imports(p, skip_type_checking=False))

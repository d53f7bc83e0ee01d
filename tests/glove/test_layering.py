"""The glove task talks to the world only through ``dressbot.sim``'s public API: no ``mujoco`` import (not
even inside a function) and no private name of another module."""

from __future__ import annotations

import ast
from pathlib import Path

import dressbot

GLOVE = Path(dressbot.__file__).parent / "tasks" / "glove"


def _imports(path: Path) -> list[tuple[str, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            out += [(node.module, a.name) for a in node.names]
    return out


def test_the_glove_task_imports_no_mujoco_and_no_private_names():
    files = sorted(GLOVE.glob("*.py"))
    assert files
    bad = [(f.name, mod, name) for f in files for mod, name in _imports(f) if mod != "__future__" and (
        mod.split(".")[0] == "mujoco" or name.startswith("_") or any(p.startswith("_") for p in mod.split(".")))]
    assert bad == []

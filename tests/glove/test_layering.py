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


#: the glove model's and finger manipulation's state-changing methods (garments/glove.py)
#: (``FingerManipulation.update`` and ``GloveCoupling.advance`` have names too common to check statically;
#: the runtime spy in tests/glove/test_coupling.py covers them)
GARMENT_WRITE_METHODS = {"pull", "set_fold", "drag_fold", "relax_fold", "place_finger", "backtrack_relax",
                         "slide_finger_off", "move_free_opening"}
#: scenario.py draws the initial state before the trial's world exists; it builds states, it is allowed to
INITIAL_CONDITIONS = {"scenario.py"}


def _garment_writes(tree: ast.AST) -> list[str]:
    """Calls of a garment write method, and assignments through a ``.state`` / ``.model`` attribute."""
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                node.func.attr in GARMENT_WRITE_METHODS:
            bad.append(f"line {node.lineno}: .{node.func.attr}()")
        targets = node.targets if isinstance(node, ast.Assign) else (
            [node.target] if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else [])
        for t in targets:
            names = {n.attr for n in ast.walk(t) if isinstance(n, ast.Attribute)}
            if names & {"state", "model", "fold_m", "contains", "finger_depth_m", "opening_root_m",
                        "free_offset_m", "root_depth_m"}:
                bad.append(f"line {node.lineno}: assignment through {sorted(names)}")
    return bad


def test_the_static_write_check_catches_a_garment_write():
    src = "def f(world, m):\n    m.state.contains[1] = (2,)\n    world.oracle.for_evaluation.pull(g)\n"
    assert len(_garment_writes(ast.parse(src))) == 2


def test_no_glove_task_module_writes_the_glove_or_calls_its_state_changing_methods():
    """Static companion of tests/glove/test_coupling.py's runtime spy: task code neither calls a garment's
    state-changing methods (whatever the receiver) nor assigns through a model's state."""
    files = [f for f in sorted(GLOVE.glob("*.py")) if f.name not in INITIAL_CONDITIONS]
    bad = {f.name: w for f in files if (w := _garment_writes(ast.parse(f.read_text(encoding="utf-8"))))}
    assert bad == {}

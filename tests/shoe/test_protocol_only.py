"""The shoe task talks to the world only through the robot protocol and sim's public API (issue 11):
no ``mujoco`` import anywhere in the package (not even inside functions) and no private name of another
module (``from m import _x`` or ``obj._x`` on anything but ``self``/``cls``)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import dressbot.tasks.shoe as shoe_pkg

FILES = sorted(Path(shoe_pkg.__file__).parent.glob("*.py"))


def violations(source: str) -> list[str]:
    """What ``source`` does that task code must not."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            bad += [f"line {node.lineno}: import {a.name}" for a in node.names if a.name.split(".")[0] == "mujoco"]
        elif isinstance(node, ast.ImportFrom):
            if (node.module or "").split(".")[0] == "mujoco":
                bad.append(f"line {node.lineno}: from {node.module} import ...")
            bad += [f"line {node.lineno}: private {a.name} from {node.module}" for a in node.names
                    if a.name.startswith("_")]
        elif isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            if not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                bad.append(f"line {node.lineno}: private attribute .{node.attr}")
    return bad


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_no_mujoco_and_no_private_names(path: Path) -> None:
    bad = violations(path.read_text(encoding="utf-8"))
    assert not bad, f"{path.name}: " + "; ".join(bad)


def test_the_check_sees_what_it_forbids() -> None:
    src = ("import mujoco\ndef f():\n    import mujoco.viewer\n    from mujoco import mj_step\n"
           "from dressbot.sim.world import _quiet_attach\nx = arm._qadr\ny = self._ok\nz = a.__class__\n")
    assert sorted(v.split(":")[0] for v in violations(src)) == ["line 1", "line 3", "line 4", "line 5", "line 6"]

"""The T-shirt task talks to the world only through the robot and camera protocols (issue 11): no
``mujoco`` import, no private name of another module, no task-side garment forces or world stepping."""

from __future__ import annotations

import ast
from pathlib import Path

import dressbot.tasks.tshirt as pkg

FILES = sorted(Path(pkg.__file__).parent.glob("*.py"))
#: calls that bypass the protocol: pushing garment forces, stepping or teleporting through the world
FORBIDDEN_CALLS = {"set_external_force", "set_q", "mj_step", "mj_forward", "step_for"}


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), str(path))


def test_the_package_has_modules():
    assert {"execution.py", "scene.py", "system.py"} <= {f.name for f in FILES}


def test_no_mujoco_import():
    for f in FILES:
        for node in ast.walk(_tree(f)):
            if isinstance(node, ast.Import):
                assert not any(a.name.split(".")[0] == "mujoco" for a in node.names), f
            elif isinstance(node, ast.ImportFrom):
                assert (node.module or "").split(".")[0] != "mujoco", f


def test_no_private_name_of_another_module():
    for f in FILES:
        for node in ast.walk(_tree(f)):
            if isinstance(node, ast.ImportFrom):
                bad = [a.name for a in node.names if a.name.startswith("_")]
                assert not bad, f"{f.name} imports {bad} from {node.module}"
            elif isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                # x._private on anything but self
                assert isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"), \
                    f"{f.name}:{node.lineno} reads {node.attr}"


def test_no_world_stepping_or_garment_forces_in_task_code():
    for f in FILES:
        for node in ast.walk(_tree(f)):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                assert node.func.attr not in FORBIDDEN_CALLS, f"{f.name}:{node.lineno} calls {node.func.attr}"

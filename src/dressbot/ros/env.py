"""Making Debian's ROS 1 Python packages importable from the project's virtual environment.

Debian 12 ships ROS 1 (``python3-rospy`` 1.15 and friends) for its own ``/usr/bin/python3``; the
project's ``.venv`` has its own interpreter and pinned packages. :func:`link_ros_packages` (run by
``scripts/setup.sh`` through ``python -m dressbot.ros.env``) makes the ROS packages importable without
letting any other Debian package shadow the venv's:

* it collects the top-level modules under ``/usr/lib/python3/dist-packages`` owned by the ROS Debian
  packages (:data:`ROS_DEBIAN_PACKAGES`) and by the ``python3-*`` packages they depend on, recursively;
* it symlinks into a dedicated directory (``<venv>/ros-site``) only those that the venv cannot already
  import (so Debian's PyYAML, numpy, ... never replace the venv's pinned ones);
* it writes a ``.pth`` file into the venv's ``site-packages`` that *appends* that directory to
  ``sys.path``, so even a later ``pip install`` of the same name in the venv wins.
"""

from __future__ import annotations

import argparse
import importlib.util
import logging
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

from dressbot.core.errors import DressbotError

log = logging.getLogger(__name__)

DEBIAN_DIST_PACKAGES = Path("/usr/lib/python3/dist-packages")
#: the Debian packages whose Python modules dressbot.ros uses (and their python3-* dependencies)
ROS_DEBIAN_PACKAGES = (
    "python3-rospy", "python3-rosbag", "python3-rostopic", "python3-rosgraph", "python3-genpy",
    "python3-genmsg", "python3-std-msgs", "python3-std-srvs", "python3-sensor-msgs",
    "python3-geometry-msgs", "python3-rosgraph-msgs", "python3-tf2-msgs", "python3-rosmaster",
    "python3-rostest", "python3-roslaunch", "python3-rosservice",
)
PTH_NAME = "zz-dressbot-ros.pth"
LINK_DIR_NAME = "ros-site"
HINT = "run `bash scripts/setup.sh` (it installs Debian's ROS 1 packages and links them into .venv)"


def _dpkg(*args: str) -> str:
    return subprocess.run(["dpkg-query", *args], check=True, capture_output=True, text=True).stdout


def _installed(pkg: str) -> bool:
    try:
        return "install ok installed" in _dpkg("-W", "-f=${Status}", pkg)
    except (subprocess.CalledProcessError, FileNotFoundError):
        return False


def python_package_closure(roots: tuple[str, ...] = ROS_DEBIAN_PACKAGES) -> list[str]:
    """The installed Debian packages ``roots`` and their ``python3-*`` dependencies, recursively."""
    seen: set[str] = set()
    todo = [p for p in roots if _installed(p)]
    while todo:
        pkg = todo.pop()
        if pkg in seen:
            continue
        seen.add(pkg)
        depends = _dpkg("-W", "-f=${Depends}", pkg)
        for alt in depends.split(","):
            name = alt.strip().split(" ")[0].split(":")[0]
            if name.startswith("python3-") and name not in seen and _installed(name):
                todo.append(name)
    return sorted(seen)


def top_level_modules(packages: list[str]) -> list[str]:
    """Top-level module entries (directories, ``.py`` and extension files) under Debian's dist-packages
    that belong to ``packages``."""
    prefix = str(DEBIAN_DIST_PACKAGES) + "/"
    names: set[str] = set()
    for pkg in packages:
        for line in _dpkg("-L", pkg).splitlines():
            if not line.startswith(prefix):
                continue
            top = line[len(prefix):].split("/")[0]
            if top and not top.endswith((".egg-info", ".dist-info", ".pth")) and top != "__pycache__":
                names.add(top)
    return sorted(names)


def _module_name(entry: str) -> str:
    return entry.split(".")[0]


def link_ros_packages(venv: Path) -> Path:
    """Link the ROS modules into ``<venv>/ros-site`` and append that directory to the venv's path.

    Returns:
        The link directory.

    Raises:
        DressbotError: the ROS Debian packages are not installed.
    """
    if not _installed("python3-rospy"):
        raise DressbotError("Debian's python3-rospy is not installed", hint=HINT)
    link_dir = venv / LINK_DIR_NAME
    link_dir.mkdir(parents=True, exist_ok=True)
    for old in link_dir.iterdir():
        if old.is_symlink():
            old.unlink()
    entries = top_level_modules(python_package_closure())
    linked = []
    for entry in entries:
        name = _module_name(entry)
        # the venv's own packages always win: link only what it cannot import
        if name in sys.modules or importlib.util.find_spec(name) is not None:
            continue
        (link_dir / entry).symlink_to(DEBIAN_DIST_PACKAGES / entry)
        linked.append(entry)
    site = Path(sysconfig.get_paths(vars={"base": str(venv), "platbase": str(venv)})["purelib"])
    (site / PTH_NAME).write_text(f"{link_dir}\n", encoding="utf-8")
    log.info("linked %d ROS modules into %s", len(linked), link_dir)
    return link_dir


def require_rospy() -> None:
    """Raise a clear error if ``rospy`` is not importable."""
    if importlib.util.find_spec("rospy") is None:
        raise DressbotError("ROS 1 (rospy) is not importable from this Python", hint=HINT)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dressbot.ros.env",
                                     description="link Debian's ROS 1 Python packages into a venv")
    parser.add_argument("--venv", default=os.environ.get("VIRTUAL_ENV", sys.prefix),
                        help="virtual environment (default: this interpreter's)")
    args = parser.parse_args(argv)
    try:
        link_dir = link_ros_packages(Path(args.venv).resolve())
    except DressbotError as exc:
        print(f"dressbot.ros.env: error: {exc}", file=sys.stderr)  # noqa: T201
        return 1
    print(f"setup: ROS 1 Python packages linked from {link_dir}")  # noqa: T201
    return 0


if __name__ == "__main__":
    sys.exit(main())

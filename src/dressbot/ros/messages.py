"""The robots' message types, generated with genpy from the ``.msg``/``.srv`` files kept in this package.

``baxter_core_msgs`` (Rethink's Baxter SDK) and ``wam_msgs``/``wam_srvs`` (Barrett's barrett-ros-pkg)
are not packaged in Debian, so their definitions live in ``dressbot/ros/definitions/`` (field lists and
constants as upstream; the md5sums of the generated classes therefore equal the upstream ones, which a
real robot checks on connection). :func:`ensure_messages` generates the Python classes once into a cache
directory keyed by the definitions' content and the genpy version (``scripts/setup.sh`` does it at
install; otherwise the first import does) and puts that directory on ``sys.path``; after it,
``import baxter_core_msgs.msg`` works as in a catkin workspace.

Dependencies (``std_msgs``, ``geometry_msgs``) are read from Debian's ``ros-*-msgs`` definition packages
(``/usr/share/<package>/msg``) or from ``ROS_PACKAGE_PATH``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
from pathlib import Path

from dressbot.core.errors import DressbotError
from dressbot.ros.env import HINT, require_rospy

DEFINITIONS = Path(__file__).with_name("definitions")
#: our packages: name -> kind ("msg" or "srv")
PACKAGES = {"baxter_core_msgs": "msg", "wam_msgs": "msg", "wam_srvs": "srv"}
#: packages whose definitions the generated ones include
DEPENDENCIES = ("std_msgs", "geometry_msgs")

_ready: Path | None = None


def _definition_files() -> list[Path]:
    return sorted(p for p in DEFINITIONS.rglob("*") if p.suffix in (".msg", ".srv"))


def definitions_digest() -> str:
    """Hash of every definition file (path and content) and of the genpy version."""
    import genpy

    h = hashlib.sha256(getattr(genpy, "__version__", "genpy").encode())
    for p in _definition_files():
        h.update(str(p.relative_to(DEFINITIONS)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_root() -> Path:
    """Where generated classes are kept: ``$DRESSBOT_ROS_MSG_CACHE``, else ``<venv>/share/dressbot-ros-msgs``
    if writable, else ``~/.cache/dressbot/ros-msgs``."""
    env = os.environ.get("DRESSBOT_ROS_MSG_CACHE")
    if env:
        return Path(env)
    venv = Path(sys.prefix) / "share" / "dressbot-ros-msgs"
    try:
        venv.mkdir(parents=True, exist_ok=True)
        if os.access(venv, os.W_OK):
            return venv
    except OSError:
        pass
    return Path.home() / ".cache" / "dressbot" / "ros-msgs"


def _dependency_dirs(package: str) -> list[str]:
    dirs = [Path("/usr/share") / package / "msg"]
    for root in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if root:
            dirs.append(Path(root) / package / "msg")
    found = [str(d) for d in dirs if d.is_dir()]
    if not found:
        raise DressbotError(f"the ROS message definitions of {package} are not installed "
                            f"(looked in {', '.join(str(d) for d in dirs)})", hint=HINT)
    return found


def generate(out_dir: Path) -> None:
    """Generate the Python classes of :data:`PACKAGES` into ``out_dir`` (one directory per package)."""
    from genpy.generate_initpy import write_modules
    from genpy.generator import MsgGenerator, SrvGenerator

    search: dict[str, list[str]] = {p: _dependency_dirs(p) for p in DEPENDENCIES}
    for package in PACKAGES:
        search[package] = [str(DEFINITIONS / package / "msg")]
    for package, kind in PACKAGES.items():
        files = sorted(str(p) for p in (DEFINITIONS / package / kind).glob(f"*.{kind}"))
        target = out_dir / package / kind
        gen = MsgGenerator() if kind == "msg" else SrvGenerator()
        rc = gen.generate_messages(package, files, str(target), search)
        if rc:
            raise DressbotError(f"genpy could not generate {package}/{kind} (exit code {rc})")
        write_modules(str(target))
        (out_dir / package / "__init__.py").write_text("", encoding="utf-8")


def ensure_messages() -> Path:
    """Generate the message classes if needed and make them importable; returns their directory."""
    global _ready
    if _ready is not None:
        return _ready
    require_rospy()
    target = cache_root() / definitions_digest()
    if not (target / ".complete").is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=".gen-"))
        try:
            generate(tmp)
            (tmp / ".complete").write_text("ok\n", encoding="utf-8")
            try:
                os.replace(tmp, target)
            except OSError:  # another process finished first: keep its copy
                if not (target / ".complete").is_file():
                    raise
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    if str(target) not in sys.path:
        sys.path.append(str(target))
    _ready = target
    return target


def main() -> int:
    path = ensure_messages()
    print(f"setup: ROS message classes (baxter_core_msgs, wam_msgs, wam_srvs) in {path}")  # noqa: T201
    return 0


if __name__ == "__main__":
    sys.exit(main())

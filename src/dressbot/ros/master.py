"""A ROS master on the loopback interface: start, probe, stop.

ROS 1 has no authentication: anyone who can reach the master (and the nodes' ports) can publish joint
commands. dressbot therefore binds everything it starts to 127.0.0.1 unless told otherwise
(``ROS_IP``); see ``docs/ros.md``, "Security".
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
import xmlrpc.client
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from dressbot.core.errors import RobotConnectionError

LOOPBACK = "127.0.0.1"


def free_port(host: str = LOOPBACK) -> int:
    """A TCP port that is free on ``host`` now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def loopback_env(env: dict[str, str] | None = None) -> dict[str, str]:
    """``env`` (default: this process's) with ``ROS_IP=127.0.0.1`` unless ``ROS_IP``/``ROS_HOSTNAME`` is
    set, so that ROS binds its servers to the loopback interface."""
    out = dict(os.environ if env is None else env)
    if not out.get("ROS_IP") and not out.get("ROS_HOSTNAME"):
        out["ROS_IP"] = LOOPBACK
    return out


def master_alive(uri: str, timeout_s: float = 0.5) -> bool:
    """Whether a ROS master answers at ``uri`` (one XML-RPC ``getPid``)."""
    parsed = urlparse(uri)
    if not parsed.hostname or not parsed.port:
        return False
    try:
        with socket.create_connection((parsed.hostname, parsed.port), timeout=timeout_s):
            pass
        proxy = xmlrpc.client.ServerProxy(uri)
        reply: Any = proxy.getPid("/dressbot_probe")
        return int(reply[0]) == 1
    except (OSError, xmlrpc.client.Error, ValueError):
        return False


def _die_with_parent() -> None:
    """In the child before exec: ask Linux to SIGTERM it when the thread that started it dies (no orphaned
    master; start masters from a thread that lives as long as they should)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class MasterProcess:
    """A ``rosmaster --core`` child process on ``127.0.0.1:<port>`` (a free port by default).

    Use as a context manager, or call :meth:`stop`. Its log goes to ``log_dir`` (default: a ``ros-log``
    directory next to nothing the user owns: ``$ROS_LOG_DIR`` or a temporary one).
    """

    def __init__(self, port: int | None = None, log_dir: str | Path | None = None, timeout_s: float = 10.0) -> None:
        exe = shutil.which("rosmaster")
        if exe is None:
            raise RobotConnectionError("rosmaster is not installed", hint="scripts/setup.sh installs Debian's ros-core")
        self.port = port or free_port()
        self.uri = f"http://{LOOPBACK}:{self.port}"
        env = loopback_env()
        if log_dir is not None:
            env["ROS_LOG_DIR"] = str(log_dir)
        env["ROS_MASTER_URI"] = self.uri
        self._proc = subprocess.Popen([exe, "--core", "-p", str(self.port), "-w", "3"], env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True, preexec_fn=_die_with_parent)
        deadline = time.monotonic() + timeout_s
        while not master_alive(self.uri):
            if self._proc.poll() is not None:
                raise RobotConnectionError(f"rosmaster exited with code {self._proc.returncode} "
                                           f"(port {self.port} in use?)")
            if time.monotonic() > deadline:
                self.stop()
                raise RobotConnectionError(f"rosmaster did not answer on {self.uri} within {timeout_s:.0f} s")
            time.sleep(0.05)

    @property
    def pid(self) -> int:
        return int(self._proc.pid)

    def kill(self) -> None:
        """Kill the master at once (SIGKILL), as a crash would."""
        if self._proc.poll() is None:
            self._proc.send_signal(signal.SIGKILL)
            self._proc.wait(timeout=5)

    def stop(self) -> None:
        """Stop the master (SIGTERM, then SIGKILL after 3 s)."""
        if self._proc.poll() is None:
            self._proc.send_signal(signal.SIGTERM)
            try:
                self._proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                self.kill()

    def __enter__(self) -> MasterProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

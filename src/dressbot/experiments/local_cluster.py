"""A real multi-node Ray cluster on one machine, for tests and benchmarks of the Ray backend.

A head node and worker nodes, each its own ``ray start --block`` process group (so one node can be killed
with everything it runs), token-authenticated (``RAY_AUTH_TOKEN`` in :attr:`LocalRayCluster.env`; a
driver must start with that environment, because Ray reads it at import), with small object stores.
``extra_paths`` are put on every node's ``PYTHONPATH`` so that trial functions outside the package
import there.
"""

from __future__ import annotations

import os
import secrets
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RAY = Path(sys.executable).with_name("ray")

#: the node watcher: one driver connected for the cluster's life, printing the live node count per input line
#: (a fresh ``ray.init`` per query costs 2-5 s of wall and ~1.5 s of CPU: Ray's import and driver start-up)
_WATCHER = """
import sys, ray
ray.init(address=sys.argv[1], log_to_driver=False)
for _ in sys.stdin:
    print(sum(1 for n in ray.nodes() if n["Alive"]), flush=True)
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class LocalRayCluster:
    """Start with :meth:`start`, add nodes with :meth:`add_worker`, :meth:`kill` one, :meth:`stop` all."""

    def __init__(self, tmp: Path, extra_paths: tuple[str | Path, ...] = (), cpus_per_node: int = 1) -> None:
        self.tmp = Path(tmp)
        self.tmp.mkdir(parents=True, exist_ok=True)
        self.cpus_per_node = cpus_per_node
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        # RAY_health_check_period_ms: the control store checks each node every 0.5 s instead of 3 s, so a
        # killed node (whose checks fail at once: connection refused) is marked dead after 5 failures in
        # ~2.5 s instead of ~15 s; a live but slow node still needs 5 checks of 10 s each to time out
        self.env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_MODE": "token",
                    "RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_health_check_period_ms": "500",
                    "PYTHONPATH": os.pathsep.join([*map(str, extra_paths), os.environ.get("PYTHONPATH", "")]
                                                  ).rstrip(os.pathsep)}
        # a temp dir of its own keeps the cluster out of /tmp/ray (where ray.init() would find it) and keeps
        # Ray's socket paths short
        self.temp_dir = tempfile.mkdtemp(prefix="dressbot-ray-")
        self.nodes: list[subprocess.Popen[bytes]] = []  # the live nodes' processes, head first
        self._started = 0
        self._watcher: subprocess.Popen[str] | None = None

    def _start(self, args: list[str], name: str) -> subprocess.Popen[bytes]:
        log = (self.tmp / f"{name}.log").open("wb")
        proc = subprocess.Popen([str(RAY), "start", "--block", "--disable-usage-stats",
                                 "--num-cpus", str(self.cpus_per_node), "--object-store-memory", "80000000",
                                 "--temp-dir", self.temp_dir, *args],
                                env=self.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        self.nodes.append(proc)
        return proc

    def start(self) -> LocalRayCluster:
        self._start(["--head", "--port", str(self.port), "--include-dashboard=false"], "head")
        self.wait_nodes(1)
        return self

    def add_worker(self) -> subprocess.Popen[bytes]:
        self._started += 1
        proc = self._start(["--address", self.address], f"worker{self._started}")
        self.wait_nodes(len(self.nodes))
        return proc

    def alive_nodes(self, timeout_s: float = 120.0) -> int:
        """How many nodes Ray's control store lists as alive (0 while the head is not reachable)."""
        if self._watcher is not None and self._watcher.poll() is not None:  # it exited (head not up yet)
            self._stop_watcher()
        w = self._watcher
        if w is None:
            with (self.tmp / "watcher.log").open("ab") as err:  # the child keeps its own descriptor
                w = self._watcher = subprocess.Popen(
                    [sys.executable, "-c", _WATCHER, self.address], env=self.env, text=True, bufsize=1,
                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err)
        assert w.stdin is not None and w.stdout is not None
        try:
            w.stdin.write("\n")
            w.stdin.flush()
        except BrokenPipeError:  # the watcher failed to connect (head not up yet): a new one next time
            self._stop_watcher()
            return 0
        ready, _, _ = select.select([w.stdout], [], [], timeout_s)
        line = w.stdout.readline() if ready else ""
        try:
            return int(line)
        except ValueError:
            self._stop_watcher()
            return 0

    def _stop_watcher(self) -> None:
        w, self._watcher = self._watcher, None
        if w is not None:
            w.kill()
            w.wait(timeout=30)
            for f in (w.stdin, w.stdout):
                if f is not None:
                    f.close()

    def wait_nodes(self, n: int, timeout_s: float = 120.0) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            if self.alive_nodes() == n:  # a killed node counts until Ray has marked it dead
                return
            time.sleep(0.2)
        raise TimeoutError(f"Ray cluster did not have {n} live nodes in {timeout_s} s (logs in {self.tmp})")

    def kill(self, proc: subprocess.Popen[bytes]) -> None:
        """SIGKILL a node's whole process group (its raylet, object store and workers)."""
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
        if proc in self.nodes:
            self.nodes.remove(proc)

    def stop(self) -> None:
        self._stop_watcher()
        for proc in list(reversed(self.nodes)):  # not `ray stop`: it would stop every Ray runtime on the machine
            self.kill(proc)
        shutil.rmtree(self.temp_dir, ignore_errors=True)

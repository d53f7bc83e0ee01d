"""The Ray backend on a real multi-node cluster (head + worker node as separate ``ray start`` processes).

The sweeps are driven from a separate process, as ``dressbot reproduce --backend ray --address ...`` is:
Ray reads its authentication settings when it is imported, so the driver starts with the cluster's token
in its environment.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dressbot.experiments.local_cluster import LocalRayCluster
from dressbot.experiments.runner import TrialSpec, load_records, run_trials

pytest.importorskip("ray")

HERE = Path(__file__).resolve().parent  # the trial module (_trials.py) must import on every node

pytestmark = pytest.mark.slow

DRIVER = """
import json, sys
from _trials import slow_trial
from dressbot.experiments.runner import TrialSpec, run_trials
specs = [TrialSpec(**s) for s in json.load(open(sys.argv[1]))]
recs = run_trials(slow_trial, specs, stream_path=sys.argv[3], backend="ray", address=sys.argv[2], progress=False)
json.dump(recs, open(sys.argv[4], "w"))
"""


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory):
    c = LocalRayCluster(tmp_path_factory.mktemp("ray"), extra_paths=(HERE,)).start()
    try:
        yield c
    finally:
        c.stop()


def _specs(tmp: Path, n: int, sleep_s: float) -> list[TrialSpec]:
    log = tmp / "executions.log"
    return [TrialSpec("test.cluster", "ours", s, {"p_success": 0.5, "log": str(log), "sleep_s": sleep_s})
            for s in range(n)]


def _drive(cluster: LocalRayCluster, specs: list[TrialSpec], tmp: Path) -> subprocess.Popen[bytes]:
    (tmp / "specs.json").write_text(json.dumps([
        {"experiment": s.experiment, "method": s.method, "seed": s.seed, "params": s.params} for s in specs]))
    return subprocess.Popen([sys.executable, "-c", DRIVER, str(tmp / "specs.json"), cluster.address,
                             str(tmp / "trials.jsonl"), str(tmp / "records.json")], env=cluster.env,
                            stdout=(tmp / "driver.log").open("wb"), stderr=subprocess.STDOUT)


def _finish(proc: subprocess.Popen[bytes], tmp: Path) -> list[dict]:
    assert proc.wait(timeout=300) == 0, (tmp / "driver.log").read_text()[-3000:]
    return json.loads((tmp / "records.json").read_text())


def test_sweep_on_two_nodes_matches_the_local_pool(cluster: LocalRayCluster, tmp_path: Path) -> None:
    from _trials import slow_trial

    worker = cluster.add_worker()
    try:
        specs = _specs(tmp_path, 24, 0.3)
        remote = _finish(_drive(cluster, specs, tmp_path), tmp_path)
        ray_pids = {line.split("\t")[1] for line in (tmp_path / "executions.log").read_text().splitlines()}
        assert len(ray_pids) >= 2  # both nodes ran trials (7 s of work, 4 in flight, one CPU per node)
        local = run_trials(slow_trial, specs, n_workers=2, progress=False)
        assert remote == local
    finally:
        cluster.kill(worker)
        cluster.wait_nodes(1)


def test_sweep_survives_a_lost_worker_node_and_runs_every_trial_once(cluster: LocalRayCluster, tmp_path: Path) -> None:
    from _trials import slow_trial

    worker = cluster.add_worker()
    specs = _specs(tmp_path, 40, 0.25)
    stream = tmp_path / "trials.jsonl"
    proc = _drive(cluster, specs, tmp_path)
    killed = False
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < 120:
        # once a quarter of the sweep is in the stream, the worker node dies (SIGKILL of all its processes)
        if stream.exists() and len(stream.read_text().splitlines()) >= 10:
            cluster.kill(worker)
            killed = True
            break
        time.sleep(0.05)
    records = _finish(proc, tmp_path)
    assert killed, "the sweep ended before the worker node was killed: the test did not test a lost node"
    ids = [r["trial_id"] for r in load_records(stream)]
    assert sorted(ids) == sorted(s.trial_id for s in specs)  # every trial exactly once in the results
    assert [r["trial_id"] for r in records] == [s.trial_id for s in specs]
    local = run_trials(slow_trial, specs, n_workers=4, progress=False)  # 4 sleeping workers: 2.5 s, not 10 s
    assert records == local  # trials re-run after the loss gave the same records (deterministic by seed)

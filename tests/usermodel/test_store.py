"""The SQLite profile store: round trips, processes, concurrent writers, crashes, corruption."""

from __future__ import annotations

import multiprocessing as mp
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dressbot.core.errors import InputError
from dressbot.usermodel.store import (
    CorruptProfileError,
    ProfileStore,
    UnknownProfileError,
    default_store_path,
)


def test_round_trip_and_revision(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    payload = {"A": 1.02, "B": -0.05, "offset": [0.45, 0.4], "note": "ñ"}
    p1 = store.write("ana", "shoe", payload, schema_version=1)
    assert p1.revision == 1
    got = store.read("ana", "shoe", schema_version=1)
    assert got.payload == payload and got.revision == 1 and got.schema_version == 1
    store.write("ana", "shoe", {"A": 2.0}, schema_version=1)
    assert store.read("ana", "shoe").revision == 2
    assert store.read("ana", "shoe").payload == {"A": 2.0}
    store.write("ana", "jacket", {"k": 3}, schema_version=4)
    assert store.namespaces("ana") == ["jacket", "shoe"]
    assert store.users() == ["ana"] and store.users("jacket") == ["ana"] and store.users("glove") == []
    assert store.delete("ana", "jacket") and not store.delete("ana", "jacket")


def test_unknown_profile_falls_back_to_defaults(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    with pytest.raises(UnknownProfileError, match="bob"):
        store.read("bob", "shoe")
    got = store.load_or_default("bob", "shoe", {"A": 1.0, "B": 0.0}, schema_version=1)
    assert got.payload == {"A": 1.0, "B": 0.0} and not got.from_store
    assert "no 'shoe' profile" in str(got.message)


def test_loaded_payload_is_completed_from_defaults(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"A": 1.5}, schema_version=1)
    got = store.load_or_default("ana", "shoe", {"A": 1.0, "B": 0.0}, schema_version=1)
    assert got.from_store and got.payload == {"A": 1.5, "B": 0.0} and got.message is None


def test_corrupt_payload_gives_clear_error_and_defaults(tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite3"
    store = ProfileStore(path)
    store.write("ana", "shoe", {"A": 1.5}, schema_version=1)
    store.write("bob", "shoe", {"A": 1.5}, schema_version=1)
    with sqlite3.connect(path) as con:
        con.execute("UPDATE profiles SET payload = '{not json' WHERE user = 'ana'")
        con.execute("UPDATE profiles SET payload = '[1, 2]' WHERE user = 'bob'")
    with pytest.raises(CorruptProfileError, match="not valid JSON"):
        store.read("ana", "shoe")
    with pytest.raises(CorruptProfileError, match="expected a JSON object"):
        store.read("bob", "shoe")
    got = store.load_or_default("ana", "shoe", {"A": 1.0}, schema_version=1)
    assert got.payload == {"A": 1.0} and not got.from_store and "not valid JSON" in str(got.message)
    # rewriting repairs it
    store.update("ana", "shoe", lambda old: {"A": 0.9} if old is None else old, schema_version=1)
    assert store.read("ana", "shoe").payload == {"A": 0.9}


def test_file_that_is_not_a_database(tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite3"
    path.write_bytes(b"this is certainly not sqlite " * 200)
    store = ProfileStore(path)
    with pytest.raises(CorruptProfileError, match="not a readable SQLite database"):
        store.read("ana", "shoe")
    got = store.load_or_default("ana", "shoe", {"A": 1.0}, schema_version=1)
    assert got.payload == {"A": 1.0} and not got.from_store


def test_schema_versions(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"a": 1}, schema_version=1)
    with pytest.raises(CorruptProfileError, match="schema version 1"):
        store.read("ana", "shoe", schema_version=2)
    migrated = store.read("ana", "shoe", schema_version=2, migrate=lambda p, v: {**p, "b": v})
    assert migrated.payload == {"a": 1, "b": 1} and migrated.schema_version == 2
    store.write("ana", "shoe", {"a": 1}, schema_version=3)
    with pytest.raises(CorruptProfileError):  # newer than the reader: no migration backwards
        store.read("ana", "shoe", schema_version=2, migrate=lambda p, v: p)


def test_bad_input_is_rejected(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    with pytest.raises(InputError, match="namespace"):
        store.write("ana", "Shoe Fit", {}, schema_version=1)
    with pytest.raises(InputError, match="user"):
        store.write("", "shoe", {}, schema_version=1)
    with pytest.raises(InputError, match="payload"):
        store.write("ana", "shoe", {"x": float("nan")}, schema_version=1)
    with pytest.raises(InputError, match="payload"):
        store.write("ana", "shoe", [1, 2], schema_version=1)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="schema_version"):
        store.write("ana", "shoe", {}, schema_version=0)


def test_failed_update_writes_nothing(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"A": 1.0}, schema_version=1)

    def boom(old: dict | None) -> dict:
        raise RuntimeError("crash inside the transaction")

    with pytest.raises(RuntimeError):
        store.update("ana", "shoe", boom, schema_version=1)
    prof = store.read("ana", "shoe")
    assert prof.payload == {"A": 1.0} and prof.revision == 1


def test_default_path_honours_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("DRESSBOT_PROFILES", raising=False)
    monkeypatch.setenv("DRESSBOT_HOME", str(tmp_path / "home"))
    assert default_store_path() == tmp_path / "home" / "profiles.sqlite3"
    monkeypatch.setenv("DRESSBOT_PROFILES", str(tmp_path / "x.db"))
    assert default_store_path() == tmp_path / "x.db"
    monkeypatch.delenv("DRESSBOT_PROFILES")
    monkeypatch.delenv("DRESSBOT_HOME")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert default_store_path() == tmp_path / "xdg" / "dressbot" / "profiles.sqlite3"


def _run_py(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=60, check=False)


def test_round_trip_across_processes(tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite3"
    r = _run_py(f"""
        from dressbot.usermodel.store import ProfileStore
        ProfileStore({str(path)!r}).write("ana", "shoe", {{"A": 1.25, "B": -0.1}}, schema_version=1)
    """)
    assert r.returncode == 0, r.stderr
    assert ProfileStore(path).read("ana", "shoe").payload == {"A": 1.25, "B": -0.1}


def test_process_killed_mid_transaction_loses_nothing(tmp_path: Path) -> None:
    path = tmp_path / "p.sqlite3"
    store = ProfileStore(path)
    store.write("ana", "shoe", {"A": 1.0}, schema_version=1)
    # the child dies (no cleanup, no rollback) while holding the write lock inside update()
    r = _run_py(f"""
        import os
        from dressbot.usermodel.store import ProfileStore
        def die(old):
            os._exit(3)
        ProfileStore({str(path)!r}).update("ana", "shoe", die, schema_version=1)
    """)
    assert r.returncode == 3, r.stderr
    prof = ProfileStore(path).read("ana", "shoe")
    assert prof.payload == {"A": 1.0} and prof.revision == 1
    store.write("ana", "shoe", {"A": 2.0}, schema_version=1)  # the lock was released by the crash
    assert store.read("ana", "shoe").revision == 2


def _increment_many(args: tuple[str, int, int]) -> int:
    path, worker, n = args
    store = ProfileStore(path, timeout_s=30.0)
    for _ in range(n):
        store.update("ana", "shoe", lambda old: {**(old or {}), "count": (old or {}).get("count", 0) + 1,
                                               f"w{worker}": (old or {}).get(f"w{worker}", 0) + 1},
                     schema_version=1)
    return n


def test_concurrent_writers_lose_no_update(tmp_path: Path) -> None:
    path = str(tmp_path / "p.sqlite3")
    n_workers, n_each = 4, 25
    ctx = mp.get_context("spawn")
    with ctx.Pool(n_workers) as pool:
        done = pool.map(_increment_many, [(path, w, n_each) for w in range(n_workers)])
    assert sum(done) == n_workers * n_each
    prof = ProfileStore(path).read("ana", "shoe")
    assert prof.payload["count"] == n_workers * n_each
    assert all(prof.payload[f"w{w}"] == n_each for w in range(n_workers))
    assert prof.revision == n_workers * n_each
    with sqlite3.connect(path) as con:
        assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


"""The SQLite profile store: round trips, processes, concurrent writers, crashes, corruption."""

from __future__ import annotations

import multiprocessing as mp
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import pytest

from dressbot.core.errors import InputError
from dressbot.usermodel.store import (
    CorruptProfileError,
    NewerSchemaError,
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
    with pytest.raises(NewerSchemaError):  # newer than the reader: no migration backwards
        store.read("ana", "shoe", schema_version=2, migrate=lambda p, v: p)


def test_newer_schema_is_never_read_modify_written(tmp_path: Path) -> None:
    """Regression (issue 15): an older client fell back to defaults on a newer profile and overwrote it."""
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"a": 1, "new_field": [1, 2]}, schema_version=3)
    calls = []
    for attempt in (
        lambda: store.update("ana", "shoe", lambda old: calls.append(old) or {"a": 2}, schema_version=2),
        lambda: store.write("ana", "shoe", {"a": 2}, schema_version=2),
        lambda: store.merge("ana", "shoe", {"a": 2}, schema_version=2),
        lambda: store.load_or_default("ana", "shoe", {"a": 0}, schema_version=2),
    ):
        with pytest.raises(NewerSchemaError, match="stored schema version 3 is newer than this dressbot's version 2"):
            attempt()
    assert calls == []  # the update function never saw the payload
    prof = store.read("ana", "shoe")
    assert prof.payload == {"a": 1, "new_field": [1, 2]} and prof.schema_version == 3 and prof.revision == 1
    assert store.merge("ana", "shoe", {"a": 5}, schema_version=3).payload == {"a": 5, "new_field": [1, 2]}


def test_shoe_profile_of_a_newer_dressbot_is_an_error_not_defaults(tmp_path: Path) -> None:
    from dressbot.tasks.shoe.personalization import SCHEMA_VERSION, load_profile

    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"A": 1.3}, schema_version=SCHEMA_VERSION + 1)
    with pytest.raises(NewerSchemaError, match=f"version {SCHEMA_VERSION}"):
        load_profile(store, "ana")


def test_merge_keeps_the_fields_another_session_changed(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"A": 1.0, "d_xy_m": 0.4, "note": "x"}, schema_version=1)
    t = time.time() + 10.0  # both sessions changed their field after the first write
    store.merge("ana", "shoe", {"A": 1.2}, schema_version=1, changed_at=t + 1.0)  # session 1
    got = store.merge("ana", "shoe", {"d_xy_m": 0.3}, schema_version=1, changed_at=t)  # session 2
    assert got.payload == {"A": 1.2, "d_xy_m": 0.3, "note": "x"} and got.revision == 3
    assert got.changed_at["A"] == t + 1.0 and got.changed_at["d_xy_m"] == t


def test_same_field_last_change_wins_with_its_time_recorded(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.merge("ana", "shoe", {"d_xy_m": 0.30}, schema_version=1, changed_at=200.0)
    # a session that changed the field earlier but saves later does not overwrite the later change
    got = store.merge("ana", "shoe", {"d_xy_m": 0.50, "d_z_m": 0.1}, schema_version=1, changed_at=150.0)
    assert got.payload == {"d_xy_m": 0.30, "d_z_m": 0.1}
    assert got.changed_at == {"d_xy_m": 200.0, "d_z_m": 150.0}
    got = store.merge("ana", "shoe", {"d_xy_m": 0.45}, schema_version=1, changed_at=250.0)
    assert got.payload["d_xy_m"] == 0.45 and store.read("ana", "shoe").changed_at["d_xy_m"] == 250.0
    with pytest.raises(InputError, match="changed_at"):
        store.merge("ana", "shoe", {"d_xy_m": 0.1}, schema_version=1, changed_at=float("nan"))
    with pytest.raises(InputError, match="payload"):
        store.merge("ana", "shoe", {"d_xy_m": float("inf")}, schema_version=1)


def test_store_of_format_1_is_migrated_with_field_times(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite3"
    with sqlite3.connect(path) as con:
        con.execute("CREATE TABLE profiles (user TEXT NOT NULL, namespace TEXT NOT NULL, schema_version INTEGER "
                    "NOT NULL, payload TEXT NOT NULL, revision INTEGER NOT NULL, updated_at TEXT NOT NULL, "
                    "PRIMARY KEY (user, namespace))")
        con.execute("INSERT INTO profiles VALUES ('ana', 'shoe', 1, '{\"A\": 1.5, \"B_rad\": 0.1}', 4, "
                    "'2024-05-01T10:00:00.000+00:00')")
        con.execute("PRAGMA user_version = 1")
    store = ProfileStore(path)
    prof = store.read("ana", "shoe")
    assert prof.payload == {"A": 1.5, "B_rad": 0.1} and prof.revision == 4
    assert prof.changed_at == {"A": 1714557600.0, "B_rad": 1714557600.0}
    with sqlite3.connect(path) as con:
        assert con.execute("PRAGMA user_version").fetchone()[0] == 2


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



def _shoe_session(path: str, change: str, loaded: Any, order: Any) -> None:
    """One assistant session of user 'ana' in its own process: load, change one thing, save."""
    from dressbot.tasks.shoe.personalization import Calibration, DeliveryOffset, load_profile, save_profile

    store = ProfileStore(path)
    prof, _ = load_profile(store, "ana")
    loaded.wait()  # both sessions hold the profile as loaded at their start
    if change == "calibration":
        prof = prof.with_calibration(Calibration(1.25, -0.1, 0.0))
    elif change == "offset_first":
        prof = prof.with_offset(DeliveryOffset(0.30, 0.20))
        order.wait()  # changed first ...
        order.wait()  # ... saved last
    elif change == "offset_second":
        order.wait()
        time.sleep(0.01)
        prof = prof.with_offset(DeliveryOffset(0.55, 0.05))
    else:
        prof = prof.with_offset(DeliveryOffset(0.35, 0.25))
    save_profile(store, "ana", prof)
    if change == "offset_second":
        order.wait()


def _run_sessions(path: str, changes: tuple[str, str]) -> None:
    ctx = mp.get_context("spawn")
    loaded, order = ctx.Barrier(2), ctx.Barrier(2)
    procs = [ctx.Process(target=_shoe_session, args=(path, c, loaded, order)) for c in changes]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0


def test_two_concurrent_sessions_of_one_user_keep_both_updates(tmp_path: Path) -> None:
    """Regression (issue 15): save_profile wrote the snapshot loaded at session start, so two sessions of
    one user lost each other's updates."""
    from dressbot.tasks.shoe.personalization import load_profile

    path = str(tmp_path / "p.sqlite3")
    _run_sessions(path, ("calibration", "offset"))
    prof, msg = load_profile(ProfileStore(path), "ana")
    assert msg is None
    assert (prof.calibration.a, prof.calibration.b_rad) == (1.25, -0.1) and prof.calibrated
    assert (prof.offset.d_xy_m, prof.offset.d_z_m) == (0.35, 0.25) and prof.adjusted


def test_concurrent_sessions_changing_one_field_keep_the_later_change(tmp_path: Path) -> None:
    from dressbot.tasks.shoe.personalization import load_profile

    path = str(tmp_path / "p.sqlite3")
    # the session that changed the offset first saves last: its older change must not win
    _run_sessions(path, ("offset_first", "offset_second"))
    store = ProfileStore(path)
    prof, _ = load_profile(store, "ana")
    assert (prof.offset.d_xy_m, prof.offset.d_z_m) == (0.55, 0.05)
    stored = store.read("ana", "shoe")
    assert stored.changed_at["d_xy_m"] == stored.changed_at["d_z_m"] and stored.revision == 2


#: the kill loop runs in a small helper process (forking the test runner itself is ~10x slower)
_KILL_LOOP = """
import json, os, random, signal, sys, time
from dressbot.usermodel.store import ProfileStore

path, n_kills = sys.argv[1], int(sys.argv[2])
store = ProfileStore(path)
store.write("ana", "shoe", {"count": 0, "pad": ""}, schema_version=1)
rng = random.Random(15)
committed, advanced, violations = 0, 0, []
for i in range(n_kills):
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # child: merge forever, reporting every committed count
        try:
            os.close(r)
            child = ProfileStore(path)
            child.read("ana", "shoe")  # connected and initialised: from here on it only writes
            os.write(w, b"R")
            c = committed
            while True:
                c += 1
                child.merge("ana", "shoe", {"count": c, "pad": "x" * (c % 64)}, schema_version=1)
                os.write(w, c.to_bytes(8, "little"))
        finally:
            os._exit(0)
    os.close(w)
    ready = os.read(r, 1)  # kill during the writes, not during the child's start-up
    time.sleep(rng.uniform(0.0, 0.010))
    os.kill(pid, signal.SIGKILL)
    os.waitpid(pid, 0)
    data = b"" if ready == b"R" else ready
    while chunk := os.read(r, 65536):
        data += chunk
    os.close(r)
    n = len(data) // 8 * 8
    reported = int.from_bytes(data[n - 8 : n], "little") if n else committed
    try:
        prof = store.read("ana", "shoe")
        count = prof.payload["count"]
        if count not in (reported, reported + 1) or prof.revision != count + 1:
            violations.append([i, reported, count, prof.revision])
    except Exception as exc:
        violations.append([i, reported, repr(exc)])
        break
    advanced += count > committed
    committed = count
print(json.dumps({"kills": i + 1, "advanced": advanced, "count": committed, "violations": violations}))
"""


def test_kill_9_during_writes_loses_no_committed_profile(tmp_path: Path) -> None:
    """1,000 writer processes killed with SIGKILL at random moments of a loop of small merges: after each
    kill the profile is readable and holds the last write the child reported as committed (or the one
    after it, committed just before the kill was delivered), and every commit is counted exactly once."""
    import json

    path = tmp_path / "p.sqlite3"
    r = subprocess.run([sys.executable, "-c", _KILL_LOOP, str(path), "1000"], capture_output=True, text=True,
                       timeout=600, check=False)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["kills"] == 1000 and res["violations"] == []
    assert res["advanced"] > 0  # writes really happened between the kills
    prof = ProfileStore(path).read("ana", "shoe")
    assert prof.payload["count"] == res["count"] and prof.revision == res["count"] + 1
    with sqlite3.connect(path) as con:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_copy_is_consistent_and_independent(tmp_path: Path) -> None:
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.write("ana", "shoe", {"A": 1.0}, schema_version=1)
    store.write("ana", "shoe", {"A": 2.0}, schema_version=1)  # committed in the WAL, not yet checkpointed
    (tmp_path / "c.sqlite3").write_text("stale")  # replaced, not appended to
    copy = store.copy_to(tmp_path / "c.sqlite3")
    got = copy.read("ana", "shoe")
    assert got.payload == {"A": 2.0} and got.revision == 2
    copy.write("ana", "shoe", {"A": 3.0}, schema_version=1)  # the two stores no longer share anything
    assert store.read("ana", "shoe").payload == {"A": 2.0} and copy.read("ana", "shoe").payload == {"A": 3.0}


def test_a_lock_while_opening_is_waited_for_not_reported_as_corruption(tmp_path: Path, monkeypatch) -> None:
    """SQLite can return "database is locked" without waiting (e.g. while another process switches a new
    store to WAL, seen once in CI in the concurrent-writers test): the store opens again until its timeout
    and then says the file is locked, never that it is damaged."""
    import dressbot.usermodel.store as store_mod

    real = store_mod.ProfileStore._initialise
    calls = {"n": 0}

    def locked_twice(self, con):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] <= 2:
            raise sqlite3.OperationalError("database is locked")
        return real(self, con)

    monkeypatch.setattr(store_mod.ProfileStore, "_initialise", locked_twice)
    store = ProfileStore(tmp_path / "p.sqlite3")
    store.update("ana", "shoe", lambda old: {"count": 1}, 1)
    assert calls["n"] == 3 and store.read("ana", "shoe").payload == {"count": 1}

    def always_locked(self, con):  # type: ignore[no-untyped-def]
        raise sqlite3.OperationalError("database is locked")

    monkeypatch.setattr(store_mod.ProfileStore, "_initialise", always_locked)
    with pytest.raises(store_mod.ProfileError, match="locked by another process") as info:
        ProfileStore(tmp_path / "q.sqlite3", timeout_s=0.05).read("ana", "shoe")
    assert not isinstance(info.value, store_mod.CorruptProfileError)

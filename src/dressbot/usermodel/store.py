"""SQLite store of per-user profiles (pointing calibration, delivery offsets, movement models, ...).

One row per ``(user, namespace)``: a JSON object payload with the ``schema_version`` its writer used
and a ``revision`` counter that grows by one on every write. Namespaces keep the systems apart
(``"shoe"`` for seed 002, ``"jacket"`` for seed 003, ...).

Durability and concurrency:

- the database runs in WAL mode with ``synchronous=FULL``; every write is one ``BEGIN IMMEDIATE``
  transaction, so a crash (even ``kill -9``) in the middle of a write leaves the previous profile
  intact, and a committed write survives a crash;
- any number of processes and threads may read and write the same file at once: writers serialise
  on SQLite's lock (waiting up to ``timeout_s``), readers see the last committed revision;
- :meth:`ProfileStore.update` is an atomic read-modify-write, so two writers never lose each other's
  changes;
- :meth:`ProfileStore.merge` writes only the fields a session changed, inside one transaction: two
  sessions of one user that change different fields both survive, and for one field the change made
  last wins (every field's time of change is recorded in the ``profile_fields`` table);
- a profile whose stored schema is newer than the caller's is never read-modify-written (nor returned
  as defaults): :class:`NewerSchemaError` names both versions.

Errors at the boundary: an unknown profile raises :class:`UnknownProfileError`, a profile that cannot
be decoded (bad JSON, not an object, newer or older schema without a migration, a file that is not a
database) raises :class:`CorruptProfileError`; :meth:`ProfileStore.load_or_default` turns both into the
caller's defaults plus a one-line message saying why. A newer stored schema raises
:class:`NewerSchemaError` everywhere (an older client must not work on defaults and later overwrite it).

Example::

    store = ProfileStore()                         # $DRESSBOT_HOME/profiles.sqlite3 or ~/.local/share/...
    store.write("ana", "shoe", {"A": 1.02, "B": -0.05}, schema_version=1)
    prof = store.read("ana", "shoe")               # Profile(payload={...}, revision=1, ...)
    got = store.load_or_default("bob", "shoe", {"A": 1.0, "B": 0.0}, schema_version=1)
    got.payload, got.from_store, got.message       # defaults, False, "no 'shoe' profile for 'bob' ..."
"""

from __future__ import annotations

import json
import logging
import math
import os
import re
import sqlite3
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from dressbot.core.errors import DressbotError, InputError

log = logging.getLogger(__name__)

#: file-format version of the database itself (``PRAGMA user_version``); 2 added ``profile_fields``
STORE_FORMAT_VERSION = 2
#: environment variable naming dressbot's data directory
HOME_ENV = "DRESSBOT_HOME"
#: environment variable naming the profile database file itself (overrides ``HOME_ENV``)
PATH_ENV = "DRESSBOT_PROFILES"
_NAMESPACE_RE = re.compile(r"^[a-z][a-z0-9_.-]{0,63}$")
_MAX_USER_LEN = 128

_SCHEMA = """
CREATE TABLE IF NOT EXISTS profiles (
    user            TEXT    NOT NULL,
    namespace       TEXT    NOT NULL,
    schema_version  INTEGER NOT NULL,
    payload         TEXT    NOT NULL,
    revision        INTEGER NOT NULL,
    updated_at      TEXT    NOT NULL,
    PRIMARY KEY (user, namespace)
);
CREATE TABLE IF NOT EXISTS profile_fields (
    user            TEXT    NOT NULL,
    namespace       TEXT    NOT NULL,
    field           TEXT    NOT NULL,
    changed_at      REAL    NOT NULL,
    PRIMARY KEY (user, namespace, field)
);
"""
Migration = Callable[[dict[str, Any], int], dict[str, Any]]


class ProfileError(DressbotError):
    """Root of the profile-store errors."""


class UnknownProfileError(ProfileError, KeyError):
    """No profile stored for this user and namespace."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class CorruptProfileError(ProfileError):
    """A stored profile (or the database file) cannot be decoded."""


class NewerSchemaError(ProfileError):
    """The stored profile was written with a newer payload schema than the caller's."""


@dataclass(frozen=True)
class Profile:
    """One stored profile.

    Attributes:
        user: user name.
        namespace: system namespace, e.g. ``"shoe"``.
        schema_version: payload schema version the writer used.
        payload: the JSON object.
        revision: number of writes of this profile so far (1 after the first write).
        updated_at: ISO 8601 UTC time of the last write.
        changed_at: time each top-level field was last changed (Unix time [s]); filled by
            :meth:`ProfileStore.merge` and :meth:`ProfileStore.read`.
    """

    user: str
    namespace: str
    schema_version: int
    payload: dict[str, Any]
    revision: int
    updated_at: str
    changed_at: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class LoadedProfile:
    """Result of :meth:`ProfileStore.load_or_default`.

    Attributes:
        payload: the stored payload, or a copy of the defaults.
        from_store: True if ``payload`` came from the store.
        revision: stored revision (0 for defaults).
        message: why the defaults were used (None when loaded from the store).
    """

    payload: dict[str, Any]
    from_store: bool
    revision: int
    message: str | None


def default_store_path() -> Path:
    """Default database path.

    ``$DRESSBOT_PROFILES`` if set, else ``$DRESSBOT_HOME/profiles.sqlite3``, else
    ``$XDG_DATA_HOME/dressbot/profiles.sqlite3`` (``~/.local/share/dressbot/profiles.sqlite3``).
    """
    explicit = os.environ.get(PATH_ENV)
    if explicit:
        return Path(explicit).expanduser()
    home = os.environ.get(HOME_ENV)
    if home:
        return Path(home).expanduser() / "profiles.sqlite3"
    data = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(data).expanduser() / "dressbot" / "profiles.sqlite3"


def check_user(user: str) -> str:
    """Validate a user name (non-empty, ≤ 128 characters, no control characters)."""
    if not isinstance(user, str) or not user.strip():
        raise InputError(f"user: expected a non-empty name, got {user!r}")
    if len(user) > _MAX_USER_LEN or any(ord(c) < 32 for c in user):
        raise InputError(f"user: at most {_MAX_USER_LEN} printable characters, got {user!r}")
    return user


def check_namespace(namespace: str) -> str:
    """Validate a namespace: lower-case letter first, then ``[a-z0-9_.-]``, ≤ 64 characters."""
    if not isinstance(namespace, str) or not _NAMESPACE_RE.match(namespace):
        raise InputError(
            f"namespace: expected a lower-case identifier like 'shoe' or 'jacket', got {namespace!r}"
        )
    return namespace


def _encode_payload(payload: dict[str, Any]) -> str:
    if not isinstance(payload, dict):
        raise InputError(f"payload: expected a JSON object (dict), got {type(payload).__name__}")
    try:
        return json.dumps(payload, allow_nan=False, sort_keys=True, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise InputError(f"payload: not JSON-serialisable without NaN/inf ({exc})") from None



def _is_lock_error(exc: sqlite3.OperationalError) -> bool:
    """SQLite's "database is locked" / "busy" (a retryable wait for another connection), not damage."""
    text = str(exc).lower()
    return "locked" in text or "busy" in text

class ProfileStore:
    """Per-user, per-namespace JSON profiles in one SQLite file.

    Safe to use from several threads (one connection per operation) and several processes.

    Args:
        path: database file; default :func:`default_store_path`. Parent directories are created.
        timeout_s: how long a writer waits for another writer's lock [s].
    """

    def __init__(self, path: str | Path | None = None, timeout_s: float = 10.0) -> None:
        self.path = Path(path).expanduser() if path is not None else default_store_path()
        if timeout_s <= 0 or not math.isfinite(timeout_s):
            raise InputError(f"timeout_s: expected a finite number > 0, got {timeout_s!r}")
        self.timeout_s = float(timeout_s)
        self._initialised = False

    # ---------------------------------------------------------------- connection handling
    def _connect(self) -> sqlite3.Connection:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ProfileError(f"profile store {self.path}: cannot create its directory ({exc})") from None
        deadline = time.monotonic() + self.timeout_s
        attempt = 0
        while True:
            try:
                con = sqlite3.connect(str(self.path), timeout=self.timeout_s, isolation_level=None)
            except sqlite3.Error as exc:
                raise ProfileError(f"profile store {self.path}: cannot open ({exc})") from None
            try:
                con.execute(f"PRAGMA busy_timeout = {int(self.timeout_s * 1000)}")
                if not self._initialised:
                    self._initialise(con)
                con.execute("PRAGMA synchronous = FULL")
                return con
            except sqlite3.OperationalError as exc:
                con.close()
                if not _is_lock_error(exc):
                    raise self._unreadable(exc) from None
                # another process holds the lock in a way SQLite does not wait for (e.g. while it switches
                # a new store to WAL): the file is fine, so wait and open again, up to the store's timeout
                if time.monotonic() >= deadline:
                    raise ProfileError(f"profile store {self.path}: locked by another process for more than "
                                       f"{self.timeout_s:g} s ({exc})") from None
                attempt += 1
                time.sleep(min(0.01 * attempt, 0.1))
            except sqlite3.DatabaseError as exc:
                con.close()
                raise self._unreadable(exc) from None

    def _unreadable(self, exc: sqlite3.DatabaseError) -> CorruptProfileError:
        return CorruptProfileError(
            f"profile store {self.path}: not a readable SQLite database ({exc})",
            hint="move the file away (profiles fall back to defaults) or set $DRESSBOT_PROFILES",
        )

    def _initialise(self, con: sqlite3.Connection) -> None:
        version = int(con.execute("PRAGMA user_version").fetchone()[0])
        if version > STORE_FORMAT_VERSION:
            raise CorruptProfileError(
                f"profile store {self.path}: format version {version} is newer than this dressbot "
                f"({STORE_FORMAT_VERSION})",
                hint="upgrade dressbot or point $DRESSBOT_PROFILES at another file",
            )
        mode = str(con.execute("PRAGMA journal_mode = WAL").fetchone()[0]).lower()
        if mode != "wal":
            log.warning("profile store %s: journal mode is %s, not WAL", self.path, mode)
        for attempt in range(50):
            try:
                con.execute("BEGIN IMMEDIATE")
                break
            except sqlite3.OperationalError as exc:  # another process is initialising
                if not _is_lock_error(exc):
                    raise
                time.sleep(0.02 * (attempt + 1))
        else:
            raise ProfileError(f"profile store {self.path}: locked for too long during set-up")
        try:
            version = int(con.execute("PRAGMA user_version").fetchone()[0])  # under the lock now
            for stmt in _SCHEMA.split(";"):
                if stmt.strip():
                    con.execute(stmt)
            if 0 < version < 2:
                self._migrate_fields(con)
            if version < STORE_FORMAT_VERSION:
                con.execute(f"PRAGMA user_version = {STORE_FORMAT_VERSION}")
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        self._initialised = True

    @staticmethod
    def _migrate_fields(con: sqlite3.Connection) -> None:
        """Format 1 -> 2: every field of every decodable payload gets its profile's last write time."""
        for user, namespace, text, updated_at in con.execute(
            "SELECT user, namespace, payload, updated_at FROM profiles"
        ).fetchall():
            try:
                payload = json.loads(text)
                t = datetime.fromisoformat(str(updated_at)).timestamp()
            except (TypeError, ValueError):
                continue
            if isinstance(payload, dict):
                con.executemany(
                    "INSERT OR IGNORE INTO profile_fields (user, namespace, field, changed_at) VALUES (?, ?, ?, ?)",
                    [(user, namespace, k, t) for k in payload],
                )

    @contextmanager
    def _transaction(self, write: bool) -> Iterator[sqlite3.Connection]:
        """One transaction: ``BEGIN IMMEDIATE`` for writes (takes the write lock up front), else DEFERRED."""
        con = self._connect()
        try:
            try:
                con.execute("BEGIN IMMEDIATE" if write else "BEGIN")
            except sqlite3.OperationalError as exc:
                raise ProfileError(
                    f"profile store {self.path}: could not lock for writing within {self.timeout_s} s ({exc})"
                ) from None
            try:
                yield con
            except BaseException:
                con.execute("ROLLBACK")
                raise
            con.execute("COMMIT")
        except sqlite3.DatabaseError as exc:
            raise CorruptProfileError(f"profile store {self.path}: database error ({exc})") from None
        finally:
            con.close()

    # ---------------------------------------------------------------- reading
    def _decode(self, row: tuple[Any, ...], user: str, namespace: str) -> Profile:
        schema_version, text, revision, updated_at = row
        for field_name, v in (("schema_version", schema_version), ("revision", revision)):
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if field_name == "schema_version" else 0):
                raise CorruptProfileError(
                    f"profile {user!r}/{namespace!r} in {self.path}: {field_name} is {v!r}, expected an integer",
                    hint=f"recalibrate, or delete it: ProfileStore.delete({user!r}, {namespace!r})",
                )
        if isinstance(text, bytes):
            try:
                text = text.decode("utf-8")
            except UnicodeDecodeError:
                text = None
        try:
            payload = json.loads(text)
        except (TypeError, json.JSONDecodeError, RecursionError) as exc:
            raise CorruptProfileError(
                f"profile {user!r}/{namespace!r} in {self.path}: payload is not valid JSON ({exc})",
                hint=f"recalibrate, or delete it: ProfileStore.delete({user!r}, {namespace!r})",
            ) from None
        if not isinstance(payload, dict):
            raise CorruptProfileError(
                f"profile {user!r}/{namespace!r} in {self.path}: payload is a {type(payload).__name__}, "
                "expected a JSON object"
            )
        return Profile(user, namespace, int(schema_version), payload, int(revision), str(updated_at))

    def _select(self, con: sqlite3.Connection, user: str, namespace: str) -> tuple[Any, ...] | None:
        row = con.execute(
            "SELECT schema_version, payload, revision, updated_at FROM profiles "
            "WHERE user = ? AND namespace = ?",
            (user, namespace),
        ).fetchone()
        return tuple(row) if row is not None else None

    def _field_times(self, con: sqlite3.Connection, user: str, namespace: str) -> dict[str, float]:
        rows = con.execute(
            "SELECT field, changed_at FROM profile_fields WHERE user = ? AND namespace = ?", (user, namespace)
        ).fetchall()
        out = {}
        for f, t in rows:
            try:
                out[str(f)] = float(t)
            except (TypeError, ValueError):
                log.warning("profile %s/%s in %s: field time of %r is %r; ignored", user, namespace, self.path, f, t)
        return out

    def _newer(self, user: str, namespace: str, stored: int, mine: int) -> NewerSchemaError:
        return NewerSchemaError(
            f"profile {user!r}/{namespace!r} in {self.path}: stored schema version {stored} is newer than "
            f"this dressbot's version {mine}; refusing to use or overwrite it",
            hint="upgrade dressbot, or use another user name or $DRESSBOT_PROFILES file",
        )

    def read(
        self,
        user: str,
        namespace: str,
        schema_version: int | None = None,
        migrate: Migration | None = None,
    ) -> Profile:
        """The stored profile of ``user`` in ``namespace``.

        Args:
            user: user name.
            namespace: e.g. ``"shoe"``.
            schema_version: the schema the caller understands; None accepts any stored version.
            migrate: ``migrate(payload, stored_version) -> payload`` for an older stored schema
                (the result is returned, not written back).

        Raises:
            UnknownProfileError: nothing stored.
            NewerSchemaError: the stored schema is newer than ``schema_version``.
            CorruptProfileError: undecodable payload, or an older schema without ``migrate``.
        """
        check_user(user)
        check_namespace(namespace)
        with self._transaction(write=False) as con:
            row = self._select(con, user, namespace)
            times = self._field_times(con, user, namespace) if row is not None else {}
        if row is None:
            raise UnknownProfileError(f"no {namespace!r} profile for user {user!r} in {self.path}")
        prof = replace(self._decode(row, user, namespace), changed_at=times)
        if schema_version is None or prof.schema_version == schema_version:
            return prof
        if prof.schema_version > schema_version:
            raise self._newer(user, namespace, prof.schema_version, schema_version)
        if migrate is not None:
            migrated = migrate(dict(prof.payload), prof.schema_version)
            return replace(prof, schema_version=schema_version, payload=migrated)
        raise CorruptProfileError(
            f"profile {user!r}/{namespace!r} in {self.path}: stored schema version {prof.schema_version}, "
            f"this code reads version {schema_version} and has no migration",
            hint="recreate the profile (e.g. recalibrate) or use a dressbot version that wrote it",
        )

    def load_or_default(
        self,
        user: str,
        namespace: str,
        defaults: dict[str, Any],
        schema_version: int,
        migrate: Migration | None = None,
    ) -> LoadedProfile:
        """The stored payload, or a copy of ``defaults`` when it is unknown or corrupt.

        A corrupt profile is logged as a warning; an unknown one at info level. Missing keys of a
        stored payload are filled from ``defaults``.

        Raises:
            NewerSchemaError: the stored schema is newer than ``schema_version`` (no silent defaults: the
                caller would later overwrite a profile it cannot read).
        """
        try:
            prof = self.read(user, namespace, schema_version=schema_version, migrate=migrate)
        except UnknownProfileError as exc:
            log.debug("%s; using defaults", exc)
            return LoadedProfile(dict(defaults), False, 0, f"{exc}; using defaults")
        except CorruptProfileError as exc:
            log.warning("%s; using defaults", exc)
            return LoadedProfile(dict(defaults), False, 0, f"{exc}; using defaults")
        return LoadedProfile({**defaults, **prof.payload}, True, prof.revision, None)

    def users(self, namespace: str | None = None) -> list[str]:
        """User names with at least one profile (in ``namespace`` if given), sorted."""
        with self._transaction(write=False) as con:
            if namespace is None:
                rows = con.execute("SELECT DISTINCT user FROM profiles ORDER BY user").fetchall()
            else:
                check_namespace(namespace)
                rows = con.execute(
                    "SELECT user FROM profiles WHERE namespace = ? ORDER BY user", (namespace,)
                ).fetchall()
        return [str(r[0]) for r in rows]

    def namespaces(self, user: str) -> list[str]:
        """Namespaces in which ``user`` has a profile, sorted."""
        check_user(user)
        with self._transaction(write=False) as con:
            rows = con.execute(
                "SELECT namespace FROM profiles WHERE user = ? ORDER BY namespace", (user,)
            ).fetchall()
        return [str(r[0]) for r in rows]

    # ---------------------------------------------------------------- writing
    @staticmethod
    def _check_schema(schema_version: int) -> None:
        if isinstance(schema_version, bool) or not isinstance(schema_version, int) or schema_version < 1:
            raise InputError(f"schema_version: expected an integer >= 1, got {schema_version!r}")

    def _locked_old(
        self, con: sqlite3.Connection, user: str, namespace: str, schema_version: int, migrate: Migration | None
    ) -> tuple[dict[str, Any] | None, int]:
        """The stored payload under the write lock (None if absent or corrupt) and its revision."""
        row = self._select(con, user, namespace)
        if row is None:
            return None, 0
        def integer(v: Any) -> bool:
            return isinstance(v, int) and not isinstance(v, bool)

        stored_version = row[0]
        revision = row[2] if integer(row[2]) and row[2] >= 0 else 0
        if integer(stored_version) and stored_version > schema_version:
            raise self._newer(user, namespace, stored_version, schema_version)
        try:
            old = self._decode(row, user, namespace).payload
        except CorruptProfileError as exc:
            log.warning("%s; overwriting it", exc)
            return None, revision
        if stored_version < schema_version and migrate is not None:
            old = migrate(dict(old), stored_version)
        return old, revision

    def _store(
        self, con: sqlite3.Connection, user: str, namespace: str, schema_version: int, payload: dict[str, Any],
        revision: int, stamps: dict[str, float], dropped: set[str],
    ) -> Profile:
        text = _encode_payload(payload)
        now = datetime.now(UTC).isoformat(timespec="milliseconds")
        con.execute(
            "INSERT INTO profiles (user, namespace, schema_version, payload, revision, updated_at) "
            "VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (user, namespace) DO UPDATE SET "
            "schema_version = excluded.schema_version, payload = excluded.payload, "
            "revision = excluded.revision, updated_at = excluded.updated_at",
            (user, namespace, schema_version, text, revision, now),
        )
        con.executemany(
            "INSERT INTO profile_fields (user, namespace, field, changed_at) VALUES (?, ?, ?, ?) "
            "ON CONFLICT (user, namespace, field) DO UPDATE SET changed_at = excluded.changed_at",
            [(user, namespace, k, t) for k, t in stamps.items()],
        )
        con.executemany("DELETE FROM profile_fields WHERE user = ? AND namespace = ? AND field = ?",
                        [(user, namespace, k) for k in dropped])
        times = self._field_times(con, user, namespace)
        return Profile(user, namespace, schema_version, json.loads(text), revision, now, times)

    def write(self, user: str, namespace: str, payload: dict[str, Any], schema_version: int) -> Profile:
        """Replace the profile of ``user`` in ``namespace`` (one transaction); returns what was stored.

        Raises:
            NewerSchemaError: the stored schema is newer than ``schema_version``.
        """
        return self.update(user, namespace, lambda _old: payload, schema_version)

    def update(
        self,
        user: str,
        namespace: str,
        fn: Callable[[dict[str, Any] | None], dict[str, Any]],
        schema_version: int,
        migrate: Migration | None = None,
    ) -> Profile:
        """Atomic read-modify-write: ``fn(old_payload or None) -> new_payload`` under the write lock.

        If ``fn`` raises, nothing is written. A stored payload that cannot be decoded is passed as None
        (and overwritten), so that recalibrating repairs a corrupt profile; an older stored schema is
        passed through ``migrate`` first when given. Fields whose value changes are stamped with the
        time of the write.

        Raises:
            NewerSchemaError: the stored schema is newer than ``schema_version`` (nothing is written).
        """
        check_user(user)
        check_namespace(namespace)
        self._check_schema(schema_version)
        with self._transaction(write=True) as con:
            old, revision = self._locked_old(con, user, namespace, schema_version, migrate)
            new = fn(None if old is None else dict(old))
            _encode_payload(new)  # validate before computing the stamps
            now = time.time()
            base = old or {}
            stamps = {k: now for k, v in new.items() if k not in base or base[k] != v}
            dropped = set(base) - set(new)
            return self._store(con, user, namespace, schema_version, new, revision + 1, stamps, dropped)

    def merge(
        self,
        user: str,
        namespace: str,
        changes: Mapping[str, Any],
        schema_version: int,
        changed_at: Mapping[str, float] | float | None = None,
        migrate: Migration | None = None,
    ) -> Profile:
        """Field-level merge of one session's changes into the stored profile (one ``BEGIN IMMEDIATE``
        transaction).

        Each field of ``changes`` replaces the stored field unless the stored one was changed later
        (last writer wins per field, by the recorded time of change); fields not in ``changes`` keep
        their stored values, so two sessions of one user that change different fields both survive.

        Args:
            user: user name.
            namespace: e.g. ``"shoe"``.
            changes: top-level payload fields this session changed, with their new values.
            schema_version: the caller's payload schema.
            changed_at: when each field was changed (Unix time [s]): one time for all, a mapping per
                field, or None for now.
            migrate: ``migrate(payload, stored_version)`` for an older stored schema (without it, the
                fields of an older payload are kept as they are).

        Returns:
            the stored profile after the merge (``changed_at`` filled).

        Raises:
            NewerSchemaError: the stored schema is newer than ``schema_version`` (nothing is written).
            InputError: a value that is not JSON-serialisable or a time that is not finite.
        """
        check_user(user)
        check_namespace(namespace)
        self._check_schema(schema_version)
        if not isinstance(changes, Mapping) or not all(isinstance(k, str) for k in changes):
            raise InputError(f"changes: expected a mapping of field names to values, got {type(changes).__name__}")
        _encode_payload(dict(changes))
        now = time.time()
        stamp: dict[str, float] = {}
        for k in changes:
            t = changed_at if isinstance(changed_at, int | float) else (changed_at or {}).get(k, now)
            if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
                raise InputError(f"changed_at[{k!r}]: expected a finite Unix time, got {t!r}")
            stamp[k] = float(t)
        with self._transaction(write=True) as con:
            old, revision = self._locked_old(con, user, namespace, schema_version, migrate)
            times = self._field_times(con, user, namespace) if old is not None else {}
            payload = dict(old or {})
            won = {k: t for k, t in stamp.items() if k not in times or t >= times[k]}
            for k in won:
                payload[k] = changes[k]
            if old is not None and not won:
                log.debug("merge %s/%s: every field was changed later by another session", user, namespace)
            return self._store(con, user, namespace, schema_version, payload, revision + 1, won, set())

    def copy_to(self, path: str | Path) -> ProfileStore:
        """A consistent copy of the whole database at ``path`` (SQLite's online backup, so the WAL's
        committed pages are included), replacing any file there; returns the copy's store."""
        dest = Path(path).expanduser()
        con = self._connect()
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.unlink(missing_ok=True)
            out = sqlite3.connect(str(dest))
            try:
                con.backup(out)
            finally:
                out.close()
        except (OSError, sqlite3.Error) as exc:
            raise ProfileError(f"profile store {self.path}: cannot copy to {dest} ({exc})") from None
        finally:
            con.close()
        return ProfileStore(dest, self.timeout_s)

    def delete(self, user: str, namespace: str) -> bool:
        """Delete one profile; returns whether it existed."""
        check_user(user)
        check_namespace(namespace)
        with self._transaction(write=True) as con:
            cur = con.execute("DELETE FROM profiles WHERE user = ? AND namespace = ?", (user, namespace))
            return cur.rowcount > 0

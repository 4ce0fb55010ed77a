"""The plan base and the learning store: one embedded SQLite file (paper §2, issue 6 §3).

What it holds
-------------
- ``problem(id, domain, problem_key, revision)``: one row per situation; ``problem_key`` is
  the caller's opaque string (domain, goal, board size), so plans are only reused where they
  mean the same; ``revision`` counts the paths stored, so a cached key index knows it is stale.
- ``state(problem_id, state_key, plan, steps, cost, quality, stored_at)``: a state met on an
  executed (or planned) path and the remaining plan from it to the goal, one IPC action a line.
  ``state_key`` is the caller's canonical encoding (same-letter blocks interchangeable), unique
  per problem; a second path through a stored state keeps the cheaper remaining plan.
- ``param(name, value)`` and ``param_history(seq, name, value, episode, note)``: the learned
  values (the threshold ``thr``, the cost models' coefficients) and every change to them.
- ``outcome(seq, episode, step, domain, problem_key, policy, dm, alternative, est_cost,
  actual_cost, travel_mm, planning_s, note)``: what each replanning decision cost — the
  learner's data.

The file is marked as ours with ``PRAGMA application_id`` and versioned with ``PRAGMA
user_version``. Only a new file (absent, or zero bytes) becomes a plan base. Any other file is
recognised from its 100-byte SQLite header, read with plain ``open``, before SQLite opens it for
writing: a file that is not SQLite, another program's SQLite file (even one holding only a view
or only a ``user_version``), a corrupt one or one written by a newer vgp is refused with a
:class:`PlanBaseError` naming it and left byte-identical (no ``-wal``/``-shm`` beside it
either: a foreign file is only ever read through an ``immutable`` connection, which neither
locks nor creates files). A new base gets its schema in one rollback-journal transaction before
it is switched to WAL, so a non-empty file without our ``application_id`` is never one of ours
half made.

Why WAL
-------
Two ``vgp run`` processes may share the default base. In write-ahead-log mode readers never
block the writer nor the writer readers, and a commit is one append to the log, so a process
killed mid-transaction leaves only uncommitted frames that the next opener ignores: the base
stays readable with every committed transaction and none of the partial one. Writes are short
``BEGIN IMMEDIATE`` transactions (the write lock is taken up front, so two writers queue on
``busy_timeout`` instead of failing on a lock upgrade). ``synchronous=NORMAL`` is durable
against a killed process; a power cut may lose the last commits but never corrupts the file.

Similarity retrieval
--------------------
:meth:`PlanBase.nearest` ranks stored states by the caller's distance, but evaluating it on
10^4 keys is too slow for a replanning decision. A cheap prefilter comes first: the problem's
keys are held in memory as a byte matrix and ranked by their position-wise mismatch count with
the query (Hamming distance, padded to the longest key), then the caller's distance is
evaluated on the ``candidates`` closest ones only. The answer is exact (up to ties) when the
caller's distance never decreases as that mismatch count grows, and the filter is good for
fixed-layout keys (one character per cell); ``candidates=None`` evaluates every stored key.
Measured on this 2-core machine: 10^4 states of 8x8 boards, 1 ms a query once the index is
loaded (15 ms for the first query of a problem, which loads it).
"""

from __future__ import annotations

import math
import os
import sqlite3
import time
import urllib.parse
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vgp.errors import VgpError
from vgp.files import not_regular

APPLICATION_ID = 0x76677062  # b"vgpb" as a big-endian int, stored in the SQLite header
SCHEMA_VERSION = 1
FILE_NAME = "plans.sqlite"
ALTERNATIVES = ("planbase", "repair", "replan")
_SQLITE_MAGIC = b"SQLite format 3\x00"
_HEADER_SIZE = 100  # the SQLite file header: user_version at byte 60, application_id at 68

_SCHEMA = """
CREATE TABLE problem (
    id          INTEGER PRIMARY KEY,
    domain      TEXT NOT NULL,
    problem_key TEXT NOT NULL,
    revision    INTEGER NOT NULL DEFAULT 0,  -- bumped by every store_path: caches compare it
    UNIQUE (domain, problem_key)
);
CREATE TABLE state (
    id         INTEGER PRIMARY KEY,
    problem_id INTEGER NOT NULL REFERENCES problem(id),
    state_key  TEXT NOT NULL,
    plan       TEXT NOT NULL,   -- remaining plan, one IPC action a line
    steps      INTEGER NOT NULL,
    cost       REAL NOT NULL,   -- of the remaining plan, domain cost units
    quality    TEXT NOT NULL,   -- 'good', 'optimal', ... as the caller says
    stored_at  REAL NOT NULL,   -- unix time [s]
    UNIQUE (problem_id, state_key)
);
CREATE TABLE param (
    name       TEXT PRIMARY KEY,
    value      REAL NOT NULL,
    updated_at REAL NOT NULL
);
CREATE TABLE param_history (
    seq     INTEGER PRIMARY KEY AUTOINCREMENT,
    name    TEXT NOT NULL,
    value   REAL NOT NULL,
    episode INTEGER,
    note    TEXT NOT NULL,
    at      REAL NOT NULL
);
CREATE INDEX param_history_name ON param_history (name, seq);
CREATE TABLE outcome (
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,
    at          REAL NOT NULL,
    episode     INTEGER,
    step        INTEGER,
    domain      TEXT,
    problem_key TEXT,
    policy      TEXT,
    dm          REAL,
    alternative TEXT NOT NULL CHECK (alternative IN ('planbase', 'repair', 'replan')),
    est_cost    REAL,
    actual_cost REAL,
    travel_mm   REAL,
    planning_s  REAL,
    note        TEXT NOT NULL DEFAULT ''
);
CREATE INDEX outcome_alternative ON outcome (alternative, seq);
"""

# Columns of an outcome row a caller may set, with the Python types accepted for each.
_OUTCOME_FIELDS: dict[str, tuple[type, ...]] = {
    "episode": (int,),
    "step": (int,),
    "domain": (str,),
    "problem_key": (str,),
    "policy": (str,),
    "dm": (int, float),
    "alternative": (str,),
    "est_cost": (int, float),
    "actual_cost": (int, float),
    "travel_mm": (int, float),
    "planning_s": (int, float),
    "note": (str,),
}
_OUTCOME_COLUMNS = ("seq", *_OUTCOME_FIELDS)
_Row = tuple[tuple[str, ...], float, str]  # a stored state's plan, cost, quality
_StateRow = tuple[str, str, int, float, str, float]  # key, plan text, steps, cost, quality, time

# SQLite primary result codes (extended code & 0xff) that say what went wrong with the file.
_SQLITE_BUSY, _SQLITE_LOCKED, _SQLITE_READONLY = 5, 6, 8
_SQLITE_IOERR, _SQLITE_CORRUPT, _SQLITE_FULL, _SQLITE_CANTOPEN = 10, 11, 13, 14
_SQLITE_NOTADB = 26


class PlanBaseError(VgpError):
    """The plan base file cannot be used; carries the file and the reason.

    ``str(e)`` is ``PATH: reason``, e.g. ``PATH: not a vgp plan base (foreign SQLite file)``.
    """

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


@dataclass(frozen=True)
class StoredPlan:
    """A stored state and its remaining plan; ``distance`` is to the query (0 = exact)."""

    state_key: str
    plan: tuple[str, ...]  # IPC actions, "(pick a c-0-1)"
    cost: float  # of the remaining plan, domain cost units
    distance: float = 0.0
    quality: str = "good"


@dataclass
class _KeyIndex:
    """One problem's stored keys as a zero-padded byte matrix, for the Hamming prefilter."""

    problem_id: int
    revision: int  # problem.revision when read
    keys: list[str]
    matrix: NDArray[np.uint8]  # (len(keys), width)


class PlanBase:
    """The plan base and learned parameters in one SQLite file (see the module docstring)."""

    def __init__(self, path: str | Path, *, timeout_s: float = 10.0) -> None:
        self.path = Path(path)
        self.timeout_s = timeout_s
        self._indexes: dict[tuple[str, str], _KeyIndex] = {}
        self._check_header()  # refuses what is not ours before SQLite may write to it
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            reason = f"cannot create directory: {e.strerror}"
            raise PlanBaseError(self.path.parent, reason) from None
        try:
            self._conn = sqlite3.connect(
                str(self.path), timeout=timeout_s, isolation_level=None, cached_statements=64
            )
        except sqlite3.Error as e:
            raise self._error(e) from None
        try:
            # PRAGMA takes no bound parameters; the value is an int we formatted ourselves.
            self._conn.execute(f"PRAGMA busy_timeout = {max(0, int(timeout_s * 1000))}")
            self._open_schema()
            self._conn.execute("PRAGMA synchronous = NORMAL")
            self._conn.execute("PRAGMA foreign_keys = ON")
        except BaseException:
            self._conn.close()
            raise

    # ---- opening -------------------------------------------------------------------------

    @staticmethod
    def default_path() -> Path:
        """``plans.sqlite`` in ``$VGP_DATA_DIR``, else ``$XDG_DATA_HOME/vgp``, else
        ``~/.local/share/vgp``."""
        own = os.environ.get("VGP_DATA_DIR")
        if own:
            return Path(own).expanduser() / FILE_NAME
        xdg = os.environ.get("XDG_DATA_HOME")
        if xdg and os.path.isabs(xdg):  # the XDG spec ignores a relative value
            return Path(xdg) / "vgp" / FILE_NAME
        return Path.home() / ".local" / "share" / "vgp" / FILE_NAME

    def _check_header(self) -> None:
        """Refuse, from the header alone, any existing non-empty file that is not ours."""
        if self.path.is_dir():
            raise PlanBaseError(self.path, "is a directory, not a plan base file")
        if (special := not_regular(self.path)) is not None:  # a FIFO's open would block
            raise PlanBaseError(self.path, special)
        try:
            with self.path.open("rb") as f:
                head = f.read(_HEADER_SIZE)
        except FileNotFoundError:
            return  # a new file
        except OSError as e:
            raise PlanBaseError(self.path, f"cannot read: {e.strerror}") from None
        if not head:
            return  # zero bytes: a new file (SQLite's view too: an empty database)
        if len(head) < _HEADER_SIZE or not head.startswith(_SQLITE_MAGIC):
            raise PlanBaseError(
                self.path, "not a vgp plan base (not an SQLite file); it was left untouched"
            )
        app = int.from_bytes(head[68:72], "big")
        version = int.from_bytes(head[60:64], "big")
        if app == APPLICATION_ID:
            if version == 0:  # ours are created with their version in one transaction
                raise PlanBaseError(self.path, _corrupt("schema version 0"))
            return  # versions and contents are checked once SQLite has it (_recognise)
        # Not ours by its header. Only a base in WAL mode whose log is not yet checkpointed
        # could hold a newer page 1 in its -wal (one made by a vgp before this check); let
        # SQLite read that one, refusing it there if it is still not ours.
        wal = Path(f"{self.path}-wal")
        if head[18] == 2 and wal.is_file() and wal.stat().st_size > 0:
            return
        raise PlanBaseError(self.path, _foreign(app, self._describe_foreign()))

    def _describe_foreign(self) -> str:
        """What a foreign SQLite file holds, read without locking or creating files."""
        uri = "file:" + urllib.parse.quote(str(self.path.resolve())) + "?mode=ro&immutable=1"
        try:
            conn = sqlite3.connect(uri, uri=True)
            try:
                version = int(conn.execute("PRAGMA user_version").fetchone()[0])
                rows = conn.execute(
                    "SELECT type, name FROM sqlite_master WHERE name NOT LIKE 'sqlite_%'"
                    " ORDER BY type = 'table' DESC, name LIMIT 5"
                ).fetchall()
            finally:
                conn.close()
        except sqlite3.Error:
            return "unreadable schema"
        by_type: dict[str, list[str]] = {}
        for kind, name in rows[:4]:
            by_type.setdefault(f"{kind}s", []).append(str(name))
        parts = [f"{kind} {', '.join(names)}" for kind, names in by_type.items()] or ["no tables"]
        if len(rows) > 4:
            parts[-1] += ", ..."
        if version:
            parts.append(f"user_version {version}")
        return "; ".join(parts)

    def _open_schema(self) -> None:
        """Recognise the file as ours (or create the schema in a new one), else refuse it."""
        try:
            if self._recognise() == "empty":
                # Still in rollback-journal mode: the schema and our marks appear in the file
                # at once, at commit, so no other process ever sees a half-made base.
                with self._write() as cur:
                    # Another process may have created it since we looked: look again, locked.
                    if self._recognise(locked=True) == "empty":  # raises unless empty or ours
                        for statement in _SCHEMA.split(";"):  # executescript would commit
                            if statement.strip():
                                cur.execute(statement)
                        cur.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                        cur.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            check = self._conn.execute("PRAGMA quick_check(1)").fetchone()[0]
            if check != "ok":
                raise PlanBaseError(self.path, _corrupt(" ".join(str(check).split())))
            self._enable_wal()  # the first write to an existing file: it is ours and sound
        except sqlite3.Error as e:
            raise self._error(e) from None

    def _enable_wal(self) -> None:
        """Switch the file to WAL (persistent: a no-op once done).

        Switching needs a moment of exclusive access, for which SQLite does not wait on
        ``busy_timeout``; two runs creating a new base at once retry here instead.
        """
        deadline = time.monotonic() + self.timeout_s
        delay = 0.001
        while True:
            try:
                mode = str(self._conn.execute("PRAGMA journal_mode = WAL").fetchone()[0])
            except sqlite3.OperationalError as e:
                busy = (getattr(e, "sqlite_errorcode", 0) & 0xFF) in (_SQLITE_BUSY, _SQLITE_LOCKED)
                if not busy or time.monotonic() > deadline:
                    raise
                time.sleep(delay)
                delay = min(2 * delay, 0.05)
                continue
            if mode.lower() != "wal":
                raise PlanBaseError(self.path, f"cannot switch to WAL mode (still {mode})")
            return

    def _recognise(self, *, locked: bool = False) -> str:
        """``ours``, or ``empty`` (no page at all: a new file); raises for anything else.

        ``locked``: inside our write transaction, where SQLite counts the page it is about to
        write; the file on disk then tells (no one else can commit meanwhile)."""
        # One statement, so one snapshot: another process may create the schema meanwhile.
        app, version, pages = self._conn.execute(
            "SELECT (SELECT application_id FROM pragma_application_id),"
            " (SELECT user_version FROM pragma_user_version),"
            " (SELECT page_count FROM pragma_page_count)"
        ).fetchone()
        if app == APPLICATION_ID:
            if version > SCHEMA_VERSION:
                raise PlanBaseError(
                    self.path,
                    f"plan base schema version {version} is newer than this vgp's "
                    f"({SCHEMA_VERSION}); upgrade vgp or use another --db",
                )
            if version < 1:
                raise PlanBaseError(self.path, _corrupt(f"schema version {version}"))
            return "ours"
        if (locked and self.path.stat().st_size == 0) or (not locked and pages == 0):
            return "empty"
        raise PlanBaseError(self.path, _foreign(int(app), self._describe_foreign()))

    def _error(self, e: sqlite3.Error) -> PlanBaseError:
        code = getattr(e, "sqlite_errorcode", 0) & 0xFF
        if code in (_SQLITE_NOTADB, _SQLITE_CORRUPT):
            return PlanBaseError(self.path, _corrupt(str(e)))
        if code in (_SQLITE_BUSY, _SQLITE_LOCKED):
            return PlanBaseError(
                self.path, f"database is locked by another process for over {self.timeout_s:g} s"
            )
        if code in (_SQLITE_READONLY, _SQLITE_CANTOPEN, _SQLITE_IOERR, _SQLITE_FULL):
            return PlanBaseError(self.path, f"cannot use the file: {e}")
        if isinstance(e, sqlite3.ProgrammingError) and "closed" in str(e):
            return PlanBaseError(self.path, "plan base is closed")
        return PlanBaseError(self.path, f"database error: {e}")

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Cursor]:
        """One short write transaction, the write lock taken up front."""
        cur = self._conn.cursor()
        cur.execute("BEGIN IMMEDIATE")
        try:
            yield cur
        except BaseException:
            if self._conn.in_transaction:
                self._conn.execute("ROLLBACK")
            raise
        else:
            cur.execute("COMMIT")

    @contextmanager
    def _guard(self) -> Iterator[None]:
        """SQLite errors become :class:`PlanBaseError` naming the file."""
        try:
            yield
        except sqlite3.Error as e:
            raise self._error(e) from None

    # ---- plans ---------------------------------------------------------------------------

    def store_path(
        self,
        domain: str,
        problem_key: str,
        states: Sequence[tuple[str, Sequence[str], float]],
        quality: str = "good",
    ) -> int:
        """Store one path: ``(state_key, remaining plan, remaining cost)`` per state, atomically.

        A state already stored for ``problem_key`` keeps the cheaper plan (the stored one on a
        tie, unless only the new one is ``optimal``). Returns the rows inserted or replaced.
        """
        rows: list[_StateRow] = []
        now = time.time()
        for state_key, plan, cost in states:
            if not isinstance(state_key, str) or not state_key:
                raise ValueError(f"state_key must be a non-empty string, not {state_key!r}")
            actions = [str(a) for a in plan]
            if any("\n" in a or not a for a in actions):
                raise ValueError(f"plan actions must be one non-empty line each: {actions!r}")
            cost = float(cost)
            if not math.isfinite(cost) or cost < 0:
                raise ValueError(f"cost must be finite and >= 0, not {cost!r}")
            rows.append((state_key, "\n".join(actions), len(actions), cost, quality, now))
        if not rows:
            return 0
        with self._guard(), self._write() as cur:
            written = self._insert_states(cur, domain, problem_key, rows)
        return written

    def _insert_states(
        self, cur: sqlite3.Cursor, domain: str, problem_key: str, rows: list[_StateRow]
    ) -> int:
        """The upsert of :meth:`store_path`, inside the caller's transaction."""
        cur.execute(
            "INSERT INTO problem (domain, problem_key) VALUES (?, ?)"
            " ON CONFLICT (domain, problem_key) DO UPDATE SET revision = revision + 1",
            (domain, problem_key),
        )
        pid = self._problem(cur, domain, problem_key)[0]
        cur.executemany(
            "INSERT INTO state (problem_id, state_key, plan, steps, cost, quality, stored_at)"
            " VALUES (?, ?, ?, ?, ?, ?, ?)"
            " ON CONFLICT (problem_id, state_key) DO UPDATE SET"
            " plan = excluded.plan, steps = excluded.steps, cost = excluded.cost,"
            " quality = excluded.quality, stored_at = excluded.stored_at"
            " WHERE excluded.cost < state.cost OR (excluded.cost = state.cost"
            " AND excluded.quality = 'optimal' AND state.quality <> 'optimal')",
            [(pid, *r) for r in rows],
        )
        return cur.rowcount

    @staticmethod
    def _problem(cur: sqlite3.Cursor, domain: str, problem_key: str) -> tuple[int, int]:
        """``(id, revision)`` of a problem, ``(-1, -1)`` when none is stored."""
        row = cur.execute(
            "SELECT id, revision FROM problem WHERE domain = ? AND problem_key = ?",
            (domain, problem_key),
        ).fetchone()
        return (-1, -1) if row is None else (int(row[0]), int(row[1]))

    def lookup(self, domain: str, problem_key: str, state_key: str) -> StoredPlan | None:
        """The stored plan from exactly this state, or None."""
        with self._guard():
            row = self._conn.execute(
                "SELECT s.plan, s.cost, s.quality FROM state s JOIN problem p"
                " ON s.problem_id = p.id"
                " WHERE p.domain = ? AND p.problem_key = ? AND s.state_key = ?",
                (domain, problem_key, state_key),
            ).fetchone()
        if row is None:
            return None
        return StoredPlan(state_key, _split_plan(row[0]), float(row[1]), 0.0, str(row[2]))

    def nearest(
        self,
        domain: str,
        problem_key: str,
        state_key: str,
        distance: Callable[[str, str], float],
        max_distance: float,
        limit: int = 1,
        *,
        candidates: int | None = 64,
    ) -> list[StoredPlan]:
        """Stored states of this problem within ``max_distance`` of ``state_key``, nearest first.

        ``distance(state_key, stored_key)`` is the caller's; it is evaluated on the
        ``candidates`` keys closest by the Hamming prefilter (every key when None). Ties are
        broken by the cheaper plan, then the key, so the answer is deterministic.
        """
        if limit < 1:
            return []
        with self._guard():
            index = self._key_index(domain, problem_key)
            if index is None or not index.keys:
                return []
            order = _prefilter(index, state_key, candidates)
            scored = []
            for i in order:
                key = index.keys[int(i)]
                d = float(distance(state_key, key))
                if d <= max_distance:
                    scored.append((d, key))
            if not scored:
                return []
            found = self._fetch(index.problem_id, [k for _, k in scored])
        ranked = []
        for d, key in scored:
            if key in found:  # absent only if deleted since the index was read
                plan, cost, quality = found[key]
                ranked.append(StoredPlan(key, plan, cost, d, quality))
        ranked.sort(key=lambda s: (s.distance, s.cost, s.state_key))
        return ranked[:limit]

    def _key_index(self, domain: str, problem_key: str) -> _KeyIndex | None:
        cur = self._conn.cursor()
        pid, revision = self._problem(cur, domain, problem_key)
        if pid < 0:
            return None
        cached = self._indexes.get((domain, problem_key))
        if cached is not None and cached.revision == revision:  # no store_path since, anywhere
            return cached
        # Read after the revision: a write in between only costs one more reload next time.
        keys = self._keys(cur, pid)
        encoded = [k.encode("utf-8") for k in keys]
        width = max((len(b) for b in encoded), default=0)
        joined = b"".join(b.ljust(width, b"\x00") for b in encoded)
        matrix = np.frombuffer(joined, dtype=np.uint8).reshape(len(keys), width)
        index = _KeyIndex(pid, revision, keys, matrix)
        self._indexes[(domain, problem_key)] = index
        return index

    @staticmethod
    def _keys(cur: sqlite3.Cursor, pid: int) -> list[str]:
        return [
            str(r[0])
            for r in cur.execute(
                "SELECT state_key FROM state WHERE problem_id = ? ORDER BY state_key", (pid,)
            )
        ]

    def _fetch(self, problem_id: int, keys: list[str]) -> dict[str, _Row]:
        out: dict[str, _Row] = {}
        for start in range(0, len(keys), 500):  # stay far below SQLite's bound-variable limit
            chunk = keys[start : start + 500]
            marks = ", ".join("?" * len(chunk))
            for key, plan, cost, quality in self._conn.execute(
                f"SELECT state_key, plan, cost, quality FROM state"
                f" WHERE problem_id = ? AND state_key IN ({marks})",
                (problem_id, *chunk),
            ):
                out[str(key)] = (_split_plan(plan), float(cost), str(quality))
        return out

    # ---- learned parameters --------------------------------------------------------------

    def get_param(self, name: str, default: float | None = None) -> float | None:
        with self._guard():
            row = self._conn.execute("SELECT value FROM param WHERE name = ?", (name,)).fetchone()
        return default if row is None else float(row[0])

    def set_param(
        self, name: str, value: float, episode: int | None = None, note: str = ""
    ) -> None:
        """Set a learned value and append the change to its history, in one transaction."""
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"parameter {name!r} must be finite, not {value!r}")
        now = time.time()
        with self._guard(), self._write() as cur:
            cur.execute(
                "INSERT INTO param (name, value, updated_at) VALUES (?, ?, ?)"
                " ON CONFLICT (name) DO UPDATE SET value = excluded.value,"
                " updated_at = excluded.updated_at",
                (name, value, now),
            )
            cur.execute(
                "INSERT INTO param_history (name, value, episode, note, at) VALUES (?, ?, ?, ?, ?)",
                (name, value, episode, note, now),
            )

    def params(self) -> dict[str, float]:
        """Every learned value by name."""
        with self._guard():
            return {
                str(n): float(v)
                for n, v in self._conn.execute("SELECT name, value FROM param ORDER BY name")
            }

    def history(self, name: str | None = None) -> list[tuple[int, str, float, int | None, str]]:
        """``(seq, name, value, episode, note)`` of every change, oldest first."""
        sql = "SELECT seq, name, value, episode, note FROM param_history"
        args: tuple[str, ...] = ()
        if name is not None:
            sql += " WHERE name = ?"
            args = (name,)
        with self._guard():
            rows = self._conn.execute(sql + " ORDER BY seq", args).fetchall()
        return [
            (int(s), str(n), float(v), None if e is None else int(e), str(t))
            for s, n, v, e, t in rows
        ]

    # ---- decision outcomes ---------------------------------------------------------------

    def record_outcome(self, **fields: Any) -> None:
        """One replanning decision and what it cost.

        Fields (all optional but ``alternative``): ``episode``, ``step``, ``domain``,
        ``problem_key``, ``policy``, ``dm``, ``alternative`` (``planbase``, ``repair`` or
        ``replan``), ``est_cost``, ``actual_cost``, ``travel_mm``, ``planning_s``, ``note``.
        """
        unknown = sorted(set(fields) - set(_OUTCOME_FIELDS))
        if unknown:
            raise ValueError(f"unknown outcome field(s): {', '.join(unknown)}")
        alternative = fields.get("alternative")
        if alternative not in ALTERNATIVES:
            raise ValueError(f"alternative must be one of {ALTERNATIVES}, not {alternative!r}")
        for name, value in fields.items():
            types = _OUTCOME_FIELDS[name]
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, types)
            ):
                raise ValueError(f"outcome field {name}={value!r} has the wrong type")
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"outcome field {name}={value!r} is not finite")
        if fields.get("note") is None:
            fields["note"] = ""
        names = list(fields)
        sql = (
            f"INSERT INTO outcome (at, {', '.join(names)})"
            f" VALUES (?, {', '.join('?' * len(names))})"
        )  # column names come from _OUTCOME_FIELDS only, never from the caller's text
        with self._guard(), self._write() as cur:
            cur.execute(sql, (time.time(), *(fields[n] for n in names)))

    def outcomes(
        self,
        alternative: str | None = None,
        *,
        domain: str | None = None,
        last: int | None = None,
    ) -> list[dict[str, Any]]:
        """Recorded outcomes, oldest first; ``last`` keeps only the most recent ones."""
        where: list[str] = []
        args: list[object] = []
        if alternative is not None:
            where.append("alternative = ?")
            args.append(alternative)
        if domain is not None:
            where.append("domain = ?")
            args.append(domain)
        sql = f"SELECT {', '.join(_OUTCOME_COLUMNS)} FROM outcome"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY seq DESC"
        if last is not None:
            sql += " LIMIT ?"
            args.append(max(0, int(last)))
        with self._guard():
            rows = self._conn.execute(sql, args).fetchall()
        return [dict(zip(_OUTCOME_COLUMNS, r, strict=True)) for r in reversed(rows)]

    # ---- the whole --------------------------------------------------------------------------

    def stats(self) -> dict[str, object]:
        """Counts and the learned values, for ``vgp stats``."""
        with self._guard():
            q = self._conn.execute
            by_alt = {
                str(a): int(n)
                for a, n in q(
                    "SELECT alternative, COUNT(*) FROM outcome"
                    " GROUP BY alternative ORDER BY alternative"
                )
            }
            by_domain = {
                str(d): int(n)
                for d, n in q(
                    "SELECT p.domain, COUNT(*) FROM state s JOIN problem p ON s.problem_id = p.id"
                    " GROUP BY p.domain ORDER BY p.domain"
                )
            }
            return {
                "path": str(self.path),
                "schema_version": SCHEMA_VERSION,
                "problems": int(q("SELECT COUNT(*) FROM problem").fetchone()[0]),
                "states": int(q("SELECT COUNT(*) FROM state").fetchone()[0]),
                "states_by_domain": by_domain,
                "outcomes": sum(by_alt.values()),
                "outcomes_by_alternative": by_alt,
                "params": self.params(),
                "param_changes": int(q("SELECT COUNT(*) FROM param_history").fetchone()[0]),
            }

    def close(self) -> None:
        self._indexes.clear()
        self._conn.close()

    def __enter__(self) -> PlanBase:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _corrupt(found: str) -> str:
    return f"database is corrupt: {found}; it was left untouched"


def _foreign(app: int, holds: str) -> str:
    what = f"application_id {app:#x}, {holds}" if app else holds
    return f"not a vgp plan base (foreign SQLite file: {what}); it was left untouched"


def _split_plan(text: str) -> tuple[str, ...]:
    return tuple(text.split("\n")) if text else ()


def _prefilter(index: _KeyIndex, query: str, candidates: int | None) -> NDArray[np.intp]:
    """Row numbers of the ``candidates`` keys with the fewest mismatched positions, best first.

    Equal counts keep the stored key order, so the candidate set is deterministic.
    """
    n, width = index.matrix.shape
    if candidates is None:
        return np.arange(n)
    q = np.zeros(width, dtype=np.uint8)
    raw = np.frombuffer(query.encode("utf-8")[:width], dtype=np.uint8)
    q[: raw.size] = raw
    mismatches = np.count_nonzero(index.matrix != q, axis=1)
    return np.argsort(mismatches, kind="stable")[: max(1, candidates)]

"""The plan base: round trip, similarity retrieval, learned values, and the file's robustness
(two concurrent writers, a killed writer, foreign, corrupt and newer files)."""

from __future__ import annotations

import hashlib
import itertools
import multiprocessing
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from vgp.errors import VgpError
from vgp.replan.planbase import APPLICATION_ID, PlanBase, PlanBaseError, StoredPlan

ROOT = Path(__file__).resolve().parents[2]
LETTERS = "AVSKPFXYZTUW"


def hamming(a: str, b: str) -> float:
    return float(sum(x != y for x, y in zip(a, b, strict=False)) + abs(len(a) - len(b)))


def random_walk(rng: np.random.Generator, steps: int, rows: int = 8, cols: int = 8,
                blocks: int = 30) -> list[str]:
    """Keys of a board whose blocks move one at a time: one character a cell, like a real key."""
    board = np.array(["."] * (rows * cols))
    board[rng.choice(rows * cols, blocks, replace=False)] = rng.choice(list(LETTERS), blocks)
    keys = ["".join(board)]
    for _ in range(steps - 1):
        full = np.flatnonzero(board != ".")
        empty = np.flatnonzero(board == ".")
        src, dst = rng.choice(full), rng.choice(empty)
        board[dst], board[src] = board[src], "."
        keys.append("".join(board))
    return keys


def path_states(keys: list[str], step_cost: float = 1.0) -> list[tuple[str, list[str], float]]:
    """Each key with the remaining plan to the last one (one action a move)."""
    n = len(keys)
    return [(k, [f"(move s{j})" for j in range(i, n - 1)], step_cost * (n - 1 - i))
            for i, k in enumerate(keys)]


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_child(script: str, *args: str) -> subprocess.Popen[str]:
    """A Python child running ``script`` (pipes on stdin, stdout, stderr)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-c", script, *args], cwd=ROOT, env=env, text=True,
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


# ---- round trip -------------------------------------------------------------------------------

def test_round_trip_every_state_exactly(tmp_path: Path) -> None:
    keys = random_walk(np.random.default_rng(1), 12)
    states = path_states(keys, 50.0)
    with PlanBase(tmp_path / "sub" / "plans.sqlite") as pb:  # creates the directories
        assert pb.store_path("mixed_pieces", "goal-1", states) == len(states)
        for key, plan, cost in states:
            got = pb.lookup("mixed_pieces", "goal-1", key)
            assert got == StoredPlan(key, tuple(plan), cost, 0.0, "good")
        assert pb.lookup("mixed_pieces", "goal-1", keys[-1]).plan == ()  # type: ignore[union-attr]
        # Another problem or domain does not see these plans.
        assert pb.lookup("mixed_pieces", "goal-2", keys[0]) is None
        assert pb.lookup("port", "goal-1", keys[0]) is None
        assert pb.lookup("mixed_pieces", "goal-1", "no such state") is None
    with PlanBase(tmp_path / "sub" / "plans.sqlite") as pb:  # and it persists
        assert pb.lookup("mixed_pieces", "goal-1", keys[3]).cost == 50.0 * 8  # type: ignore[union-attr]


def test_a_stored_state_keeps_the_cheaper_plan(tmp_path: Path) -> None:
    with PlanBase(tmp_path / "p.sqlite") as pb:
        pb.store_path("d", "g", [("s0", ["(a)", "(b)"], 10.0), ("s1", ["(b)"], 5.0)])
        # s0 cheaper now, s1 dearer, s2 new: two rows written.
        written = pb.store_path("d", "g", [("s0", ["(c)"], 7.0), ("s1", ["(d)", "(e)"], 6.0),
                                           ("s2", [], 0.0)])
        assert written == 2
        assert pb.lookup("d", "g", "s0") == StoredPlan("s0", ("(c)",), 7.0)
        assert pb.lookup("d", "g", "s1") == StoredPlan("s1", ("(b)",), 5.0)
        # A tie keeps the stored plan, unless only the new one is known optimal.
        assert pb.store_path("d", "g", [("s1", ["(f)"], 5.0)]) == 0
        assert pb.store_path("d", "g", [("s1", ["(f)"], 5.0)], quality="optimal") == 1
        assert pb.lookup("d", "g", "s1") == StoredPlan("s1", ("(f)",), 5.0, 0.0, "optimal")
        assert pb.stats()["states"] == 3


def test_bad_rows_are_refused_before_anything_is_written(tmp_path: Path) -> None:
    no_plan: list[str] = []
    bad_rows = [("", no_plan, 0.0), ("s", ["(a)\n(b)"], 1.0), ("s", no_plan, float("nan")),
                ("s", no_plan, -1.0)]
    with PlanBase(tmp_path / "p.sqlite") as pb:
        for bad in bad_rows:
            with pytest.raises(ValueError):
                pb.store_path("d", "g", [("ok", no_plan, 0.0), bad])
        assert pb.lookup("d", "g", "ok") is None
        assert pb.stats()["states"] == 0


# ---- similarity retrieval ---------------------------------------------------------------------

def test_nearest_ranks_by_the_callers_distance(tmp_path: Path) -> None:
    with PlanBase(tmp_path / "p.sqlite") as pb:
        pb.store_path("d", "g", [("AAAA", ["(x)"], 3.0), ("AABB", ["(y)"], 1.0),
                                 ("ABBB", [], 0.0), ("BBBB", ["(z)", "(z)"], 2.0)])
        pb.store_path("d", "other", [("AAAB", [], 0.0)])  # closest, but another problem
        got = pb.nearest("d", "g", "AAAB", hamming, max_distance=2.0, limit=10)
        # AABB and AAAA are 1 away (the cheaper plan first), ABBB 2, BBBB 3 (too far).
        assert [(s.state_key, s.distance) for s in got] == [
            ("AABB", 1.0), ("AAAA", 1.0), ("ABBB", 2.0)]
        assert got[0] == StoredPlan("AABB", ("(y)",), 1.0, 1.0)
        assert pb.nearest("d", "g", "AAAB", hamming, 2.0, limit=2) == got[:2]
        assert pb.nearest("d", "g", "AAAB", hamming, max_distance=0.5) == []
        assert pb.nearest("d", "g", "AAAA", hamming, 5.0)[0].distance == 0.0
        assert pb.nearest("d", "nothing stored", "AAAA", hamming, 5.0) == []


def test_nearest_tie_break_is_cost_then_key(tmp_path: Path) -> None:
    with PlanBase(tmp_path / "p.sqlite") as pb:
        pb.store_path("d", "g", [("AAAA", ["(x)"], 3.0), ("AABB", ["(y)"], 1.0),
                                 ("ABAB", ["(w)"], 1.0)])
        got = pb.nearest("d", "g", "AAAB", hamming, 1.0, limit=3)
        assert [s.state_key for s in got] == ["AABB", "ABAB", "AAAA"]


def brute_force(rows: list[tuple[str, float]], query: str, dist: object, max_d: float,
                limit: int) -> list[tuple[str, float]]:
    scored = [(dist(query, k), c, k) for k, c in rows]  # type: ignore[operator]
    scored = sorted(s for s in scored if s[0] <= max_d)
    return [(k, d) for d, _, k in scored[:limit]]


def test_nearest_against_brute_force(tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    rows: dict[str, float] = {}
    with PlanBase(tmp_path / "p.sqlite") as pb:
        for _ in range(30):
            states = path_states(random_walk(rng, 20), float(rng.integers(1, 9)))
            pb.store_path("mixed_pieces", "g", states)
            for k, _, c in states:
                rows[k] = min(c, rows.get(k, c))
        assert pb.stats()["states"] == len(rows)

        # A distance unrelated to key positions: exhaustive mode must agree with brute force.
        def odd(a: str, b: str) -> float:
            return abs(a.count("A") - b.count("A")) + (sum(map(ord, b)) % 3) * 0.5

        def weighted(a: str, b: str) -> float:
            return sum((i % 5 + 1) * (x != y) for i, (x, y) in enumerate(zip(a, b, strict=True)))

        for q in random_walk(rng, 6):
            for dist in (odd, weighted):
                want = brute_force(list(rows.items()), q, dist, 40.0, 7)
                got = pb.nearest("mixed_pieces", "g", q, dist, 40.0, 7, candidates=None)
                assert [(s.state_key, s.distance) for s in got] == want
            # Hamming is what the prefilter ranks by, so the default prefilter is exact here
            # (on the distances; among more than `candidates` ties it may pick other keys).
            want = brute_force(list(rows.items()), q, hamming, 64.0, 5)
            got = pb.nearest("mixed_pieces", "g", q, hamming, 64.0, 5)
            assert [s.distance for s in got] == [d for _, d in want]
            for s in got:
                assert s.cost == rows[s.state_key]
                assert s.distance == hamming(q, s.state_key)


def test_nearest_sees_other_connections_writes(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    with PlanBase(db) as a, PlanBase(db) as b:
        a.store_path("d", "g", [("AAAA", [], 0.0)])
        assert a.nearest("d", "g", "BBBA", hamming, 9.0)[0].state_key == "AAAA"  # index cached
        b.store_path("d", "g", [("BBBB", ["(q)"], 1.0)])
        assert a.nearest("d", "g", "BBBA", hamming, 9.0)[0].state_key == "BBBB"
        a.store_path("d", "g", [("BBBA", ["(r)"], 2.0)])  # its own write too
        assert a.nearest("d", "g", "BBBA", hamming, 9.0)[0].distance == 0.0


def test_nearest_scales_to_ten_thousand_states(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    with PlanBase(tmp_path / "p.sqlite") as pb:
        distinct: set[str] = set()
        for _ in range(200):
            keys = random_walk(rng, 50)
            pb.store_path("mixed_pieces", "g8x8", path_states(keys))
            distinct.update(keys)
        assert pb.stats()["states"] == len(distinct) > 9_900
        queries = random_walk(rng, 21)
        pb.nearest("mixed_pieces", "g8x8", queries[0], hamming, 64.0)  # loads the key index
        index = pb._indexes[("mixed_pieces", "g8x8")]
        compared: list[str] = []

        def distance(a: str, b: str) -> float:
            compared.append(b)
            return hamming(a, b)

        for q in queries[1:]:
            compared.clear()
            got = pb.nearest("mixed_pieces", "g8x8", q, distance, 64.0, limit=3)
            assert len(got) == 3 and got[0].distance <= got[2].distance
            # the caller's distance on the prefilter's 64 keys only, not on all 10,000
            assert 3 <= len(compared) <= 64
        assert pb._indexes[("mixed_pieces", "g8x8")] is index  # read once, not per query
        # Its time (a few ms a query) is not asserted: no bench measures it yet.


# ---- learned values and outcomes --------------------------------------------------------------

def test_params_and_their_history(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    with PlanBase(db) as pb:
        assert pb.get_param("thr") is None
        assert pb.get_param("thr", 2.5) == 2.5
        pb.set_param("thr", 3.7, note="seeded start")
        pb.set_param("repair.per_s", 0.25, episode=0)
        pb.set_param("thr", 2.9, episode=1, note="learned")
        with pytest.raises(ValueError):
            pb.set_param("thr", float("inf"))
    with PlanBase(db) as pb:
        assert pb.get_param("thr") == 2.9
        assert pb.params() == {"repair.per_s": 0.25, "thr": 2.9}
        assert pb.history() == [(1, "thr", 3.7, None, "seeded start"),
                                (2, "repair.per_s", 0.25, 0, ""), (3, "thr", 2.9, 1, "learned")]
        assert [h[2] for h in pb.history("thr")] == [3.7, 2.9]


def test_outcomes(tmp_path: Path) -> None:
    with PlanBase(tmp_path / "p.sqlite") as pb:
        pb.record_outcome(episode=1, step=4, domain="mixed_pieces", problem_key="g", dm=1.5,
                          alternative="repair", est_cost=120.0, actual_cost=131.5,
                          travel_mm=130.0, planning_s=0.015)
        pb.record_outcome(episode=1, step=9, dm=6, alternative="replan", planning_s=0.2)
        pb.record_outcome(episode=2, step=1, alternative="planbase", policy="learned")
        for bad in ({"alternative": "pray"}, {"alternative": "repair", "cost": 3.0},
                    {"alternative": "repair", "dm": "big"}, {"alternative": "repair",
                                                             "dm": float("nan")}, {}):
            with pytest.raises(ValueError):
                pb.record_outcome(**bad)
        rows = pb.outcomes()
        assert [r["alternative"] for r in rows] == ["repair", "replan", "planbase"]
        assert rows[0] == {"seq": 1, "episode": 1, "step": 4, "domain": "mixed_pieces",
                           "problem_key": "g", "policy": None, "dm": 1.5,
                           "alternative": "repair", "est_cost": 120.0, "actual_cost": 131.5,
                           "travel_mm": 130.0, "planning_s": 0.015, "note": ""}
        assert [r["step"] for r in pb.outcomes("replan")] == [9]
        assert [r["seq"] for r in pb.outcomes(last=2)] == [2, 3]
        assert [r["seq"] for r in pb.outcomes(domain="mixed_pieces")] == [1]
        pb.set_param("thr", 1.0)
        s = pb.stats()
        assert s["outcomes"] == 3
        assert s["outcomes_by_alternative"] == {"planbase": 1, "repair": 1, "replan": 1}
        assert s["params"] == {"thr": 1.0} and s["schema_version"] == 1


def test_default_path(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("VGP_DATA_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert PlanBase.default_path() == tmp_path / "mine" / "plans.sqlite"
    monkeypatch.setenv("VGP_DATA_DIR", "")
    assert PlanBase.default_path() == tmp_path / "xdg" / "vgp" / "plans.sqlite"
    monkeypatch.setenv("XDG_DATA_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    home_data = tmp_path / "home" / ".local" / "share" / "vgp"
    assert PlanBase.default_path() == home_data / "plans.sqlite"


# ---- files that are not ours ------------------------------------------------------------------

def test_foreign_sqlite_file_is_refused_and_kept(tmp_path: Path) -> None:
    db = tmp_path / "theirs.sqlite"
    with sqlite3.connect(db) as c:
        c.execute("CREATE TABLE invoices (id INTEGER PRIMARY KEY, amount REAL)")
        c.execute("INSERT INTO invoices (amount) VALUES (12.5)")
    c.close()
    before = digest(db)
    with pytest.raises(PlanBaseError) as e:
        PlanBase(db)
    assert isinstance(e.value, VgpError) and e.value.path == str(db)
    assert str(e.value).startswith(f"{db}: not a vgp plan base (foreign SQLite file")
    assert "invoices" in str(e.value)
    assert digest(db) == before
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT amount FROM invoices").fetchall() == [(12.5,)]
    c.close()


def test_other_application_id_is_refused(tmp_path: Path) -> None:
    db = tmp_path / "other.sqlite"
    c = sqlite3.connect(db)
    c.execute("PRAGMA application_id = 1234")
    c.execute("CREATE TABLE problem (id INTEGER)")  # even with a table name like ours
    c.commit()
    c.close()
    with pytest.raises(PlanBaseError, match="application_id 0x4d2"):
        PlanBase(db)


def _only_a_view(c: sqlite3.Connection) -> None:
    c.execute("CREATE VIEW answer AS SELECT 42 AS n")


def _only_a_user_version(c: sqlite3.Connection) -> None:
    c.execute("PRAGMA user_version = 7")


def _other_tables_in_wal_mode(c: sqlite3.Connection) -> None:
    c.execute("PRAGMA journal_mode = WAL")
    c.execute("CREATE TABLE notes (body TEXT)")
    c.execute("INSERT INTO notes VALUES ('keep me')")


def _our_id_but_no_version(c: sqlite3.Connection) -> None:
    c.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    c.execute("CREATE TABLE problem (id INTEGER)")


@pytest.mark.parametrize(("make", "says"), [
    (_only_a_view, "foreign SQLite file: views answer"),
    (_only_a_user_version, "foreign SQLite file: no tables; user_version 7"),
    (_other_tables_in_wal_mode, "foreign SQLite file: tables notes"),
    (_our_id_but_no_version, "database is corrupt: schema version 0"),
])
def test_only_a_new_file_becomes_a_plan_base(tmp_path: Path, make: object, says: str) -> None:
    # Issue 15 class 6: such files used to be given vgp's schema and switched to WAL (exit 0).
    db = tmp_path / "theirs.sqlite"
    c = sqlite3.connect(db, isolation_level=None)
    make(c)  # type: ignore[operator]
    c.close()
    assert not Path(f"{db}-wal").exists()
    before = digest(db)
    with pytest.raises(PlanBaseError) as e:
        PlanBase(db)
    message = str(e.value)
    assert says in message and message.endswith("it was left untouched"), message
    assert "\n" not in message
    assert digest(db) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs.sqlite"]  # no -wal, -shm
    # and at the command line: one line, exit 2
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    scenario = ROOT / "problems" / "mixed_pieces" / "tiny.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "vgp.cli", "run", str(scenario), "--symbolic", "--db", str(db)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and says in proc.stderr and "Traceback" not in proc.stderr
    assert digest(db) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs.sqlite"]


def test_not_sqlite_file_is_refused_and_kept(tmp_path: Path) -> None:
    db = tmp_path / "notes.txt"
    db.write_text("my notes, not a database\n" * 50, encoding="utf-8")
    before = digest(db)
    with pytest.raises(PlanBaseError, match=r"not a vgp plan base \(not an SQLite file\)"):
        PlanBase(db)
    assert digest(db) == before
    assert not Path(f"{db}-wal").exists()
    with pytest.raises(PlanBaseError, match="is a directory"):
        PlanBase(tmp_path)


@pytest.mark.parametrize("damage", ["inner pages", "first page", "truncated"])
def test_corrupt_file_is_refused_and_kept(tmp_path: Path, damage: str) -> None:
    db = tmp_path / "p.sqlite"
    with PlanBase(db) as pb:
        for i in range(20):
            pb.store_path("d", f"g{i}", [(f"s{i}-{j}" * 20, ["(a)"] * 30, 1.0) for j in range(30)])
    assert not Path(f"{db}-wal").exists()  # the last close checkpointed the log
    assert db.stat().st_size > 20 * 4096
    data = bytearray(db.read_bytes())
    if damage == "inner pages":
        data[4 * 4096 : 9 * 4096] = b"\xab" * (5 * 4096)  # garbage over five b-tree pages
    elif damage == "first page":
        data[100:4096] = b"\xab" * 3996  # the schema's root page, header intact
    else:
        del data[len(data) // 3 :]
    db.write_bytes(bytes(data))
    before = digest(db)
    with pytest.raises(PlanBaseError, match="database is corrupt") as e:
        PlanBase(db)
    assert e.value.path == str(db) and "\n" not in str(e.value)
    assert digest(db) == before


def test_an_empty_file_becomes_a_plan_base(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    db.touch()  # SQLite's view too: a zero-length file is an empty database
    with PlanBase(db) as pb:
        pb.store_path("d", "g", [("s", [], 0.0)])
    with PlanBase(db) as pb:
        assert pb.lookup("d", "g", "s") is not None


def test_a_base_whose_first_page_is_still_in_the_log_is_ours(tmp_path: Path) -> None:
    # Bases made before the header check got their schema after the switch to WAL: until a
    # checkpoint, the file's own header does not carry our application_id yet.
    from vgp.replan.planbase import _SCHEMA

    db = tmp_path / "p.sqlite"
    c = sqlite3.connect(db, isolation_level=None)
    c.execute("PRAGMA journal_mode = WAL")
    c.execute("PRAGMA wal_autocheckpoint = 0")
    c.execute("BEGIN")
    for statement in _SCHEMA.split(";"):
        if statement.strip():
            c.execute(statement)
    c.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    c.execute("PRAGMA user_version = 1")
    c.execute("COMMIT")
    assert db.read_bytes()[68:72] == b"\0\0\0\0"  # not in the file's header yet
    with PlanBase(db) as pb:
        assert pb.store_path("d", "g", [("s", [], 0.0)]) == 1
    c.close()


def test_newer_schema_is_refused(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    PlanBase(db).close()
    c = sqlite3.connect(db)
    assert c.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    c.execute("PRAGMA user_version = 99")
    c.commit()
    c.close()
    with pytest.raises(PlanBaseError, match="schema version 99 is newer"):
        PlanBase(db)


def test_closed_and_locked(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    pb = PlanBase(db, timeout_s=0.2)
    other = sqlite3.connect(db, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")  # another process holding the write lock too long
    # it waits its own timeout_s (SQLite's busy timeout), not the default 10 s
    assert pb._conn.execute("PRAGMA busy_timeout").fetchone()[0] == 200
    with pytest.raises(PlanBaseError, match=r"locked by another process for over 0\.2 s"):
        pb.store_path("d", "g", [("s", [], 0.0)])
    assert pb.lookup("d", "g", "s") is None  # readers are not blocked in WAL mode
    other.execute("ROLLBACK")
    other.close()
    assert pb.store_path("d", "g", [("s", [], 0.0)]) == 1
    pb.close()
    with pytest.raises(PlanBaseError, match="closed"):
        pb.lookup("d", "g", "s")


# ---- two runs at once, and a killed run -------------------------------------------------------

WRITER = """
import sys
from vgp.replan.planbase import PlanBase
path, tag, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.stdin.readline()  # start together
with PlanBase(path) as pb:  # both may be the first to open a new file
    for i in range(n):
        pb.store_path("d", "own-" + tag, [(f"{tag}-{i}-{j}", ["(a)"] * (4 - j), 4.0 - j)
                                          for j in range(5)])
        # The same state in both runs; each is cheaper on half of them.
        cheap = (i % 2 == 0) == (tag == "a")
        pb.store_path("d", "shared", [(f"s-{i}", [f"({tag})"], 1.0 if cheap else 2.0)])
        pb.record_outcome(episode=i, step=0, alternative="repair", policy=tag, dm=1.0)
        pb.set_param("thr-" + tag, float(i), episode=i)
print("done", flush=True)
"""


def test_two_concurrent_writers_lose_nothing(tmp_path: Path) -> None:
    db = tmp_path / "new" / "plans.sqlite"
    n = 60
    procs = [run_child(WRITER, str(db), tag, str(n)) for tag in "ab"]
    for p in procs:  # both are started (imports done or not) before either may write
        assert p.stdin is not None
        p.stdin.write("go\n")
        p.stdin.flush()
    results = [p.communicate(timeout=60) for p in procs]
    for p, (out, err) in zip(procs, results, strict=True):
        assert p.returncode == 0, err
        assert out.strip() == "done"
    with PlanBase(db) as pb:
        for tag in "ab":
            for i in range(n):
                for j in range(5):
                    got = pb.lookup("d", "own-" + tag, f"{tag}-{i}-{j}")
                    assert got == StoredPlan(f"{tag}-{i}-{j}", ("(a)",) * (4 - j), 4.0 - j)
            assert pb.get_param("thr-" + tag) == float(n - 1)
            assert len(pb.history("thr-" + tag)) == n
        for i in range(n):
            assert pb.lookup("d", "shared", f"s-{i}") == StoredPlan(
                f"s-{i}", ("(a)" if i % 2 == 0 else "(b)",), 1.0)
        s = pb.stats()
        assert s["states"] == 2 * n * 5 + n and s["problems"] == 3
        assert s["outcomes"] == 2 * n
        assert sorted(r["policy"] for r in pb.outcomes()) == ["a"] * n + ["b"] * n


OPENER = """
import sys
from vgp.replan.planbase import PlanBase
sys.stdin.readline()
with PlanBase(sys.argv[1]) as pb:
    pb.store_path("d", "g", [(sys.argv[2], [], 0.0)])
"""


def test_runs_creating_a_new_base_at_once(tmp_path: Path) -> None:
    # Creating the schema and switching to WAL race when several runs find no file.
    for round_ in range(2):
        db = tmp_path / str(round_) / "plans.sqlite"
        procs = [run_child(OPENER, str(db), f"run{k}") for k in range(4)]
        for p in procs:
            assert p.stdin is not None
            p.stdin.write("go\n")
            p.stdin.flush()
        for p in procs:
            _, err = p.communicate(timeout=60)
            assert p.returncode == 0, err
        with PlanBase(db) as pb:
            assert pb.stats()["states"] == 4


KILLED_MID_TRANSACTION = """
import sys, time
from vgp.replan.planbase import PlanBase
pb = PlanBase(sys.argv[1])
pb.store_path("d", "p", [("committed-0", ["(a)", "(b)"], 2.0), ("committed-1", ["(b)"], 1.0)])
pb.set_param("thr", 1.0)
pb._conn.execute("PRAGMA cache_size = 4")  # spill the open transaction's pages into the log
with pb._write() as cur:
    rows = [(f"partial-{i}", "(b)" * 50, 1, 1.0, "good", 0.0) for i in range(3000)]
    pb._insert_states(cur, "d", "p", rows)
    pb._insert_states(cur, "d", "new-problem", rows[:10])
    cur.execute("UPDATE param SET value = 99 WHERE name = 'thr'")
    print("mid", flush=True)
    time.sleep(60)
"""


def test_writer_killed_mid_transaction(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    p = run_child(KILLED_MID_TRANSACTION, str(db))
    assert p.stdout is not None
    line = p.stdout.readline()
    assert line.strip() == "mid", p.stderr.read() if p.stderr else ""
    wal = Path(f"{db}-wal")
    assert wal.stat().st_size > 100 * 4096  # uncommitted frames are on disk
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=10)
    assert p.returncode == -signal.SIGKILL
    with PlanBase(db) as pb:
        assert pb.lookup("d", "p", "committed-0") == StoredPlan("committed-0", ("(a)", "(b)"), 2.0)
        assert pb.lookup("d", "p", "committed-1") is not None
        assert pb.lookup("d", "p", "partial-0") is None
        assert pb.lookup("d", "new-problem", "partial-0") is None
        assert pb.get_param("thr") == 1.0
        s = pb.stats()
        assert s["states"] == 2 and s["problems"] == 1
        assert pb.store_path("d", "p", [("after", [], 0.0)]) == 1  # and it is writable
    c = sqlite3.connect(db)
    assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    c.close()


KILLED_IN_A_LOOP = """
import sys
from vgp.replan.planbase import PlanBase
pb = PlanBase(sys.argv[1])
i = 0
while True:
    pb.store_path("d", "p", [(f"path{i}-{j}", ["(a)"] * (j % 9), 1.0) for j in range(200)])
    print(i, flush=True)
    i += 1
"""


def test_writer_killed_at_any_moment_keeps_whole_paths(tmp_path: Path) -> None:
    db = tmp_path / "p.sqlite"
    p = run_child(KILLED_IN_A_LOOP, str(db))
    assert p.stdout is not None
    acknowledged = -1
    while acknowledged < 10:
        line = p.stdout.readline()
        assert line, p.stderr.read() if p.stderr else ""
        acknowledged = int(line)
    time.sleep(0.002)  # the child just printed: let it get into the next store_path
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=10)
    with PlanBase(db) as pb:
        present = [sum(pb.lookup("d", "p", f"path{i}-{j}") is not None for j in range(200))
                   for i in range(acknowledged + 20)]
    assert all(n in (0, 200) for n in present)  # every path whole or absent
    assert all(n == 200 for n in present[: acknowledged + 1])  # every acknowledged one there


# ---- kill -9 at random moments, with concurrent writers (issue 15 class 6) --------------------

def acknowledging_writer(path: str, side: str, tag: str, ready: Any) -> None:
    """Store paths and params in a loop; after each commit returns, report its id in ``side``
    (flushed and fsynced, so a report outlives a kill)."""
    with PlanBase(path) as pb, open(side, "a", encoding="utf-8") as acks:
        ready.set()
        for i in itertools.count():
            ident = f"{tag}-{i}"
            pb.store_path("d", "p", [(f"{ident}/{j}", ["(a)"] * (5 - j), 5.0 - j)
                                     for j in range(6)])
            acks.write(f"path {ident}\n")
            acks.flush()
            os.fsync(acks.fileno())
            pb.set_param("p-" + ident, float(i), episode=i)
            acks.write(f"param {ident} {i}\n")
            acks.flush()
            os.fsync(acks.fileno())


def test_kill_9_at_random_moments_among_concurrent_writers(tmp_path: Path) -> None:
    import random

    db = tmp_path / "new" / "plans.sqlite"
    side = tmp_path / "acks.txt"
    rng = random.Random(15)  # the kill moments and victims: the same on every run
    lives = itertools.count()
    slots: list[multiprocessing.process.BaseProcess] = []

    # Forked from this process (the planbase module is loaded, no connection is open), so a
    # restart costs milliseconds, not an interpreter start-up.
    ctx = multiprocessing.get_context("fork")

    def start() -> multiprocessing.process.BaseProcess:
        ready = ctx.Event()
        p = ctx.Process(target=acknowledging_writer, args=(str(db), str(side),
                                                          f"w{next(lives)}", ready))
        p.start()
        assert ready.wait(30), "the writer did not open the base"
        return p

    def kill(p: multiprocessing.process.BaseProcess) -> None:
        assert p.pid is not None and p.is_alive()  # still writing: no error ended it
        os.kill(p.pid, signal.SIGKILL)
        p.join(30)
        assert p.exitcode == -signal.SIGKILL

    try:
        slots = [start() for _ in range(3)]  # three concurrent writers
        for _ in range(20):
            time.sleep(rng.uniform(0.0, 0.25))
            victim = rng.randrange(3)
            kill(slots[victim])
            slots[victim] = start()  # restart after each kill
        time.sleep(0.1)
    finally:
        for p in slots:
            kill(p)
    c = sqlite3.connect(db)
    assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    c.close()
    text = side.read_text(encoding="utf-8")
    acks = [line.split() for line in text.split("\n")[:-1]]  # a cut last line is no report
    paths = {a[1] for a in acks if a[0] == "path"}
    params = {a[1]: float(a[2]) for a in acks if a[0] == "param"}
    assert len(paths) >= 20 and len({p.split("-")[0] for p in paths}) >= 10  # many lives wrote
    with PlanBase(db) as pb:
        stored = {k for k in pb._keys(pb._conn.cursor(), pb._problem(pb._conn.cursor(), "d",
                                                                        "p")[0])}
        for ident in paths:  # nothing a writer saw committed is lost
            for j in range(6):
                assert pb.lookup("d", "p", f"{ident}/{j}") == StoredPlan(
                    f"{ident}/{j}", ("(a)",) * (5 - j), 5.0 - j)
        for ident, value in params.items():
            assert pb.get_param("p-" + ident) == value
    # every path whole or absent, reported or not (a kill after the commit, before the report)
    by_path: dict[str, int] = {}
    for key in stored:
        ident = key.split("/")[0]
        by_path[ident] = by_path.get(ident, 0) + 1
    assert set(by_path.values()) == {6}
    assert paths <= set(by_path)

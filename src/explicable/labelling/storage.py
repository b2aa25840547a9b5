"""SQLite storage of the labelling app: annotators, plans, per-step answers, scores.

The database runs in WAL mode with ``synchronous=FULL``; every answer is its own committed
transaction before the server acknowledges it, so nothing acknowledged is lost when the
server process dies. One :class:`Storage` is shared by the server's worker threads (a lock
serialises its use of the single connection); other processes (``label export``/``stats``)
can read at the same time.

Schema (version 1)::

    meta(key PRIMARY KEY, value)
    plans(id INTEGER PRIMARY KEY, record_id UNIQUE, position, record)   -- record: dataset line
    annotators(id INTEGER PRIMARY KEY, name, token UNIQUE, created)
    answers(annotator_id, plan_id, step, current, next, answered,       -- current/next: JSON
            PRIMARY KEY(annotator_id, plan_id, step))
    scores(annotator_id, plan_id, score, scored, PRIMARY KEY(annotator_id, plan_id))

``step`` is the index ``i`` of action ``a_i`` (0 = the start, whose current label is
``START``).
"""

from __future__ import annotations

import json
import secrets
import sqlite3
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from explicable.errors import InputError
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record, dumps_record, parse_record

SCHEMA_VERSION = "1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS plans (
    id INTEGER PRIMARY KEY,
    record_id TEXT NOT NULL UNIQUE,
    position INTEGER NOT NULL,
    record TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS annotators (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL,
    token TEXT NOT NULL UNIQUE,
    created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS answers (
    annotator_id INTEGER NOT NULL REFERENCES annotators(id),
    plan_id INTEGER NOT NULL REFERENCES plans(id),
    step INTEGER NOT NULL,
    current TEXT NOT NULL,
    next TEXT NOT NULL,
    answered REAL NOT NULL,
    PRIMARY KEY (annotator_id, plan_id, step));
CREATE TABLE IF NOT EXISTS scores (
    annotator_id INTEGER NOT NULL REFERENCES annotators(id),
    plan_id INTEGER NOT NULL REFERENCES plans(id),
    score INTEGER NOT NULL CHECK (score BETWEEN 1 AND 10),
    scored REAL NOT NULL,
    PRIMARY KEY (annotator_id, plan_id));
"""


@dataclass(frozen=True)
class Annotator:
    id: int
    name: str
    token: str


@dataclass(frozen=True)
class StoredPlan:
    """A plan of the study: its row id, its place in the dataset order and its record."""

    id: int
    position: int
    record: Record


class Storage:
    """The labelling database at ``path`` (created when missing)."""

    def __init__(self, path: str | Path, *, create: bool = True):
        self.path = Path(path)
        self._lock = threading.RLock()
        self._plans: list[StoredPlan] | None = None
        if not create and not self.path.exists():
            raise InputError("labelling database not found", self.path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path, check_same_thread=False, timeout=30,
                                       isolation_level=None)
            self._db.execute("PRAGMA busy_timeout = 30000")
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            self._db.execute("PRAGMA foreign_keys = ON")
            self._db.executescript(_SCHEMA)
            with self._tx() as db:
                row = db.execute("SELECT value FROM meta WHERE key='schema'").fetchone()
                if row is None:
                    db.execute("INSERT INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
                elif row[0] != SCHEMA_VERSION:
                    raise InputError(f"unsupported database schema version {row[0]}", self.path)
        except sqlite3.DatabaseError as exc:
            raise InputError(f"not a usable labelling database: {exc}", self.path) from None

    # -- plumbing ------------------------------------------------------------------------
    @contextmanager
    def _tx(self) -> Iterator[sqlite3.Connection]:
        """One committed transaction (``BEGIN IMMEDIATE`` ... ``COMMIT``)."""
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def _read(self, sql: str, params: Sequence = ()) -> list[tuple]:
        with self._lock:
            return self._db.execute(sql, params).fetchall()

    def close(self) -> None:
        with self._lock:
            self._db.close()

    # -- plans ---------------------------------------------------------------------------
    def load_plans(self, records: Iterable[Record]) -> int:
        """Store the study's plans (new ones appended in order). A record whose id is
        already stored must be identical, so stored answers keep their meaning."""
        added = 0
        with self._tx() as db:
            known = {rid: text for rid, text in db.execute("SELECT record_id, record FROM plans")}
            pos = db.execute("SELECT COALESCE(MAX(position), -1) FROM plans").fetchone()[0]
            for r in records:
                text = dumps_record(r)
                if r.id in known:
                    if known[r.id] != text:
                        raise InputError(f"record {r.id!r} differs from the plan of that id "
                                         "already in the database", self.path)
                    continue
                pos += 1
                db.execute("INSERT INTO plans (record_id, position, record) VALUES (?, ?, ?)",
                           (r.id, pos, text))
                known[r.id] = text
                added += 1
        self._plans = None
        return added

    def plans(self) -> list[StoredPlan]:
        """All plans in study order."""
        if self._plans is None:
            rows = self._read("SELECT id, position, record FROM plans ORDER BY position")
            self._plans = [StoredPlan(i, p, parse_record(t, self.path)) for i, p, t in rows]
        return self._plans

    def plan_by_record_id(self, record_id: str) -> StoredPlan | None:
        return next((p for p in self.plans() if p.record.id == record_id), None)

    # -- annotators ----------------------------------------------------------------------
    def add_annotator(self, name: str) -> Annotator:
        """A new annotator with a fresh random token (``secrets.token_urlsafe``)."""
        token = secrets.token_urlsafe(24)
        with self._tx() as db:
            cur = db.execute("INSERT INTO annotators (name, token, created) VALUES (?, ?, ?)",
                             (name, token, time.time()))
            aid = int(cur.lastrowid)
        return Annotator(aid, name, token)

    def annotator_by_token(self, token: str) -> Annotator | None:
        rows = self._read("SELECT id, name, token FROM annotators WHERE token = ?", (token,))
        return Annotator(*rows[0]) if rows else None

    def annotators(self) -> list[Annotator]:
        return [Annotator(*r) for r in self._read("SELECT id, name, token FROM annotators "
                                                  "ORDER BY id")]

    # -- answers -------------------------------------------------------------------------
    def save_answer(self, annotator_id: int, plan_id: int, step: int, label: LabelPair) -> None:
        """Store (or revise) the answer for one step, committed before returning."""
        with self._tx() as db:
            db.execute("INSERT INTO answers VALUES (?, ?, ?, ?, ?, ?) "
                       "ON CONFLICT (annotator_id, plan_id, step) DO UPDATE SET "
                       "current = excluded.current, next = excluded.next, "
                       "answered = excluded.answered",
                       (annotator_id, plan_id, step, json.dumps(sorted(label.current)),
                        json.dumps(sorted(label.next)), time.time()))

    def save_score(self, annotator_id: int, plan_id: int, score: int) -> None:
        """Store (or revise) the 1-10 score of a whole plan."""
        with self._tx() as db:
            db.execute("INSERT INTO scores VALUES (?, ?, ?, ?) "
                       "ON CONFLICT (annotator_id, plan_id) DO UPDATE SET "
                       "score = excluded.score, scored = excluded.scored",
                       (annotator_id, plan_id, score, time.time()))

    def answers(self, annotator_id: int, plan_id: int) -> dict[int, LabelPair]:
        """step -> answer of one annotator for one plan."""
        rows = self._read("SELECT step, current, next FROM answers "
                          "WHERE annotator_id = ? AND plan_id = ?", (annotator_id, plan_id))
        return {s: LabelPair(frozenset(json.loads(c)), frozenset(json.loads(n)))
                for s, c, n in rows}

    def annotator_answers(self, annotator_id: int) -> dict[int, dict[int, LabelPair]]:
        """plan id -> step -> answer, for one annotator."""
        out: dict[int, dict[int, LabelPair]] = {}
        for p, s, c, n in self._read("SELECT plan_id, step, current, next FROM answers "
                                     "WHERE annotator_id = ?", (annotator_id,)):
            out.setdefault(p, {})[s] = LabelPair(frozenset(json.loads(c)),
                                                 frozenset(json.loads(n)))
        return out

    def annotator_scores(self, annotator_id: int) -> dict[int, int]:
        """plan id -> score, for one annotator."""
        return dict(self._read("SELECT plan_id, score FROM scores WHERE annotator_id = ?",
                               (annotator_id,)))

    def all_answers(self) -> dict[tuple[int, int], dict[int, LabelPair]]:
        """(annotator id, plan id) -> step -> answer, for everyone."""
        out: dict[tuple[int, int], dict[int, LabelPair]] = {}
        for a, p, s, c, n in self._read("SELECT annotator_id, plan_id, step, current, next "
                                        "FROM answers"):
            out.setdefault((a, p), {})[s] = LabelPair(frozenset(json.loads(c)),
                                                      frozenset(json.loads(n)))
        return out

    def score(self, annotator_id: int, plan_id: int) -> int | None:
        rows = self._read("SELECT score FROM scores WHERE annotator_id = ? AND plan_id = ?",
                          (annotator_id, plan_id))
        return rows[0][0] if rows else None

    def all_scores(self) -> dict[tuple[int, int], int]:
        return {(a, p): s for a, p, s in self._read("SELECT annotator_id, plan_id, score "
                                                    "FROM scores")}

    def answer_count(self) -> int:
        return self._read("SELECT COUNT(*) FROM answers")[0][0]

    def last_activity(self) -> dict[int, float]:
        """annotator id -> time of their latest answer or score."""
        rows = self._read("SELECT annotator_id, MAX(t) FROM (SELECT annotator_id, answered AS t "
                          "FROM answers UNION ALL SELECT annotator_id, scored FROM scores) "
                          "GROUP BY annotator_id")
        return dict(rows)

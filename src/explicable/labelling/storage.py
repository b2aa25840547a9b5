"""SQLite storage of the labelling app: plans, participants, per-step answers (every
revision kept), step views, scores.

The database runs in WAL mode with ``synchronous=FULL``; every answer is its own committed
transaction before the server acknowledges it, so nothing acknowledged is lost when the
server process dies. One :class:`Storage` is shared by the server's worker threads (a lock
serialises its use of the single connection); other processes (``label export``/``stats``)
read at the same time through a read-only connection (``Storage(path, writable=False)``),
which never changes the file.

A database is bound to one dataset: its fingerprint (SHA-256 of the plans' canonical
lines, in order) is stored at the first start and a later start with other plans is
refused. Schema (version 2)::

    meta(key PRIMARY KEY, value)             -- schema, dataset fingerprint, design
    plans(id INTEGER PRIMARY KEY, record_id UNIQUE, position, record)
    participants(id, pseudonym UNIQUE, name, token UNIQUE, invitation UNIQUE, params,
                 plans, created, finished, excluded, withdrawn)
    invitations(token PRIMARY KEY, created)
    answers(id, participant_id, plan_id, step, revision, current, next, answered,
            UNIQUE(participant_id, plan_id, step, revision))   -- current/next: JSON
    views(participant_id, plan_id, step, shown, PRIMARY KEY(participant_id, plan_id, step))
    scores(participant_id, plan_id, score, scored, PRIMARY KEY(participant_id, plan_id))

``step`` is the index ``i`` of action ``a_i`` (0 = the start, whose current label is
``START``); a view of step ``N + 1`` is the plan's score page. ``params`` holds the
recruitment-platform parameters of the participant's link (JSON), ``plans`` the ids of
the plans assigned to them, in their order (JSON).
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import sqlite3
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record, dumps_record, parse_record

SCHEMA_VERSION = "2"
TABLES = ("meta", "plans", "participants", "invitations", "answers", "views", "scores")

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE plans (
    id INTEGER PRIMARY KEY,
    record_id TEXT NOT NULL UNIQUE,
    position INTEGER NOT NULL,
    record TEXT NOT NULL);
CREATE TABLE participants (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    pseudonym TEXT NOT NULL UNIQUE,
    name TEXT NOT NULL,
    token TEXT NOT NULL UNIQUE,
    invitation TEXT UNIQUE,
    params TEXT NOT NULL,
    plans TEXT NOT NULL,
    created REAL NOT NULL,
    finished REAL,
    excluded INTEGER NOT NULL DEFAULT 0,
    withdrawn REAL);
CREATE TABLE invitations (token TEXT PRIMARY KEY, created REAL NOT NULL);
CREATE TABLE answers (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    plan_id INTEGER NOT NULL REFERENCES plans(id),
    step INTEGER NOT NULL,
    revision INTEGER NOT NULL,
    current TEXT NOT NULL,
    next TEXT NOT NULL,
    answered REAL NOT NULL,
    UNIQUE (participant_id, plan_id, step, revision));
CREATE TABLE views (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    plan_id INTEGER NOT NULL REFERENCES plans(id),
    step INTEGER NOT NULL,
    shown REAL NOT NULL,
    PRIMARY KEY (participant_id, plan_id, step));
CREATE TABLE scores (
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    plan_id INTEGER NOT NULL REFERENCES plans(id),
    score INTEGER NOT NULL CHECK (score BETWEEN 1 AND 10),
    scored REAL NOT NULL,
    PRIMARY KEY (participant_id, plan_id));
"""


@dataclass(frozen=True)
class Participant:
    """One person in the study. ``plans`` are the assigned plan row ids, in their order."""

    id: int
    pseudonym: str
    name: str
    token: str
    params: dict[str, str]
    plans: tuple[int, ...]
    created: float
    finished: float | None
    excluded: bool
    withdrawn: float | None

    @property
    def active(self) -> bool:
        return self.withdrawn is None and not self.excluded


@dataclass(frozen=True)
class Answer:
    """One revision of one step's answer."""

    step: int
    revision: int
    label: LabelPair
    answered: float


@dataclass
class Progress:
    """Everything stored for one participant and one plan."""

    answers: dict[int, list[Answer]] = field(default_factory=dict)   # step -> revisions
    views: dict[int, float] = field(default_factory=dict)            # step -> first shown
    score: int | None = None
    scored: float | None = None


@dataclass(frozen=True)
class StoredPlan:
    """A plan of the study: its row id, its place in the dataset order and its record."""

    id: int
    position: int
    record: Record


def fingerprint(records: Sequence[Record]) -> str:
    """SHA-256 of the records' canonical lines, in order."""
    h = hashlib.sha256()
    for r in records:
        h.update(dumps_record(r).encode("utf-8") + b"\n")
    return h.hexdigest()


class Storage:
    """The labelling database at ``path``.

    ``writable=True`` (the server) creates the file when missing and checks at once that
    it can be written; ``writable=False`` (export, stats) opens an existing study database
    read-only and never changes it. A file that is not a labelling database is refused
    untouched (:class:`InputError`)."""

    def __init__(self, path: str | Path, *, writable: bool = True):
        self.path = Path(path)
        self.writable = writable
        self._lock = threading.RLock()
        self._plans: list[StoredPlan] | None = None
        self._db = self._connect()
        try:
            self._check_or_create()
        except BaseException:
            self._db.close()
            raise

    # -- opening -------------------------------------------------------------------------
    def _connect(self) -> sqlite3.Connection:
        p = self.path
        if p.is_dir():
            raise InputError("is a folder, not a database file", p)
        if not self.writable:
            if not p.exists():
                raise InputError("labelling database not found", p)
            if p.stat().st_size == 0:
                raise InputError("empty file, not a labelling database", p)
            uri = "file:" + _uri_path(p)
            last: sqlite3.Error | None = None
            for mode in ("?mode=ro", "?mode=ro&immutable=1"):
                try:
                    db = sqlite3.connect(uri + mode, uri=True, check_same_thread=False,
                                         timeout=30, isolation_level=None)
                    db.execute("SELECT name FROM sqlite_master LIMIT 1").fetchall()
                    return db
                except sqlite3.Error as exc:
                    last = exc
            if "not a database" in str(last):
                raise InputError(f"not a labelling database ({last})", p)
            raise InputError(f"cannot read the database: {last}", p)
        if not p.parent.exists():
            try:
                p.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise InputError(f"cannot create the database's folder: "
                                 f"{exc.strerror or exc}", p) from None
        elif not p.parent.is_dir():
            raise InputError(f"cannot create the database: {p.parent} is not a folder", p)
        # SQLite needs to write the file and, for its journal, the folder
        if (p.exists() and not os.access(p, os.W_OK)) or not os.access(p.parent, os.W_OK):
            raise InputError("the database (or its folder) is read-only; the server must "
                             "be able to write it", p)
        try:
            db = sqlite3.connect(p, check_same_thread=False, timeout=30, isolation_level=None)
            db.execute("PRAGMA busy_timeout = 30000")
            return db
        except sqlite3.Error as exc:
            raise InputError(f"cannot open the database: {exc}", p) from None

    def _check_or_create(self) -> None:
        try:
            names = {r[0] for r in self._db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as exc:
            raise InputError(f"not a labelling database: {exc}", self.path) from None
        if names:
            if "meta" not in names:
                raise InputError("not a labelling database (it has other tables: "
                                 f"{', '.join(sorted(names)[:5])})", self.path)
            try:
                row = self._db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
            except sqlite3.DatabaseError as exc:
                raise InputError(f"not a labelling database: {exc}", self.path) from None
            if row is None:
                raise InputError("not a labelling database (no schema version)", self.path)
            if row[0] != SCHEMA_VERSION:
                raise InputError(f"unsupported labelling database schema version {row[0]} "
                                 f"(this version reads {SCHEMA_VERSION}); start a new --db",
                                 self.path)
            missing = set(TABLES) - names
            if missing:
                raise InputError(f"damaged labelling database: missing tables "
                                 f"{', '.join(sorted(missing))}", self.path)
        elif not self.writable:
            raise InputError("not a labelling database (it holds no tables)", self.path)
        if not self.writable:
            return
        try:
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            self._db.execute("PRAGMA foreign_keys = ON")
            with self._tx() as db:
                if not names:
                    for stmt in _SCHEMA.split(";"):
                        if stmt.strip():
                            db.execute(stmt)
                    db.execute("INSERT INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
                # a write at start: a read-only file or folder is caught here, not at the
                # first join
                db.execute("INSERT INTO meta VALUES ('opened', ?) ON CONFLICT (key) DO "
                           "UPDATE SET value = excluded.value", (str(time.time()),))
        except sqlite3.OperationalError as exc:
            text = str(exc)
            if "readonly" in text or "read-only" in text:
                raise InputError("the database (or its folder) is read-only; the server "
                                 "must be able to write it", self.path) from None
            raise InputError(f"cannot write the database: {text}", self.path) from None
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

    @contextmanager
    def transaction(self) -> Iterator[None]:
        """Group several calls into one transaction (check-then-write, across processes)."""
        with self._lock:
            if self._db.in_transaction:
                yield
                return
            with self._tx():
                yield

    def _exec(self, sql: str, params: Sequence = ()) -> sqlite3.Cursor:
        with self._lock:
            if self._db.in_transaction:
                return self._db.execute(sql, params)
            with self._tx() as db:
                return db.execute(sql, params)

    def _read(self, sql: str, params: Sequence = ()) -> list[tuple]:
        with self._lock:
            return self._db.execute(sql, params).fetchall()

    def close(self) -> None:
        with self._lock:
            self._db.close()

    @property
    def lock(self) -> threading.RLock:
        """The lock that serialises use of the connection; hold it to make several calls
        atomic within this process (:meth:`transaction` also makes them atomic across
        processes)."""
        return self._lock

    def meta(self, key: str) -> str | None:
        rows = self._read("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

    def set_meta(self, key: str, value: str) -> None:
        self._exec("INSERT INTO meta VALUES (?, ?) ON CONFLICT (key) DO UPDATE SET "
                   "value = excluded.value", (key, value))

    # -- plans ---------------------------------------------------------------------------
    def bind(self, records: Sequence[Record], design: dict[str, Any] | None = None) -> None:
        """Store the study's plans at the first start; later starts must bring the same
        plans (fingerprint) and the same study design, so stored answers keep their
        meaning and two servers never disagree on what is left."""
        fp = fingerprint(records)
        design_text = json.dumps(design or {}, sort_keys=True)
        with self._tx() as db:
            row = db.execute("SELECT value FROM meta WHERE key = 'dataset'").fetchone()
            if row is None:
                for pos, r in enumerate(records):
                    db.execute("INSERT INTO plans (record_id, position, record) VALUES "
                               "(?, ?, ?)", (r.id, pos, dumps_record(r)))
                db.execute("INSERT INTO meta VALUES ('dataset', ?)", (fp,))
                db.execute("INSERT INTO meta VALUES ('design', ?)", (design_text,))
            else:
                if row[0] != fp:
                    raise InputError(
                        f"this database belongs to another dataset (fingerprint "
                        f"{row[0][:12]}, these plans {fp[:12]}); use a new --db for other "
                        "plans", self.path)
                old = db.execute("SELECT value FROM meta WHERE key = 'design'").fetchone()
                if old is not None and old[0] != design_text:
                    changed = _changed_keys(json.loads(old[0]), design or {})
                    raise InputError(
                        "the study file's design differs from the one this database was "
                        f"started with ({', '.join(changed)}); keep it or use a new --db",
                        self.path)
        self._plans = None

    def plans(self) -> list[StoredPlan]:
        """All plans in dataset order."""
        if self._plans is None:
            rows = self._read("SELECT id, position, record FROM plans ORDER BY position")
            self._plans = [StoredPlan(i, p, parse_record(t, self.path)) for i, p, t in rows]
        return self._plans

    def plan(self, plan_id: int) -> StoredPlan | None:
        return next((p for p in self.plans() if p.id == plan_id), None)

    def plan_by_record_id(self, record_id: str) -> StoredPlan | None:
        return next((p for p in self.plans() if p.record.id == record_id), None)

    # -- participants --------------------------------------------------------------------
    _P_COLS = ("id, pseudonym, name, token, params, plans, created, finished, excluded, "
               "withdrawn")

    @staticmethod
    def _participant(row: tuple) -> Participant:
        i, pseudo, name, token, params, plans, created, finished, excluded, withdrawn = row
        return Participant(i, pseudo, name, token, json.loads(params), tuple(json.loads(plans)),
                           created, finished, bool(excluded), withdrawn)

    def add_participant(self, name: str, params: dict[str, str], plans: Sequence[int],
                        invitation: str | None = None) -> Participant:
        """A new participant with a fresh random token (``secrets.token_urlsafe``) and a
        pseudonym ``P<id>``."""
        token = secrets.token_urlsafe(24)
        with self.transaction():
            cur = self._exec(
                "INSERT INTO participants (pseudonym, name, token, invitation, params, plans, "
                "created) VALUES (?, ?, ?, ?, ?, ?, ?)",
                ("?" + token, name, token, invitation, json.dumps(params, sort_keys=True),
                 json.dumps(list(plans)), time.time()))
            pid = int(cur.lastrowid)
            self._exec("UPDATE participants SET pseudonym = ? WHERE id = ?", (f"P{pid:03d}", pid))
        got = self.participant(pid)
        assert got is not None
        return got

    def participant(self, participant_id: int) -> Participant | None:
        if not -2**63 <= participant_id < 2**63:  # no SQLite integer: no such participant
            return None
        rows = self._read(f"SELECT {self._P_COLS} FROM participants WHERE id = ?",
                          (participant_id,))
        return self._participant(rows[0]) if rows else None

    def participant_by_token(self, token: str) -> Participant | None:
        rows = self._read(f"SELECT {self._P_COLS} FROM participants WHERE token = ?", (token,))
        return self._participant(rows[0]) if rows else None

    def participant_by_invitation(self, invitation: str) -> Participant | None:
        rows = self._read(f"SELECT {self._P_COLS} FROM participants WHERE invitation = ?",
                          (invitation,))
        return self._participant(rows[0]) if rows else None

    def participants(self) -> list[Participant]:
        return [self._participant(r) for r in self._read(
            f"SELECT {self._P_COLS} FROM participants ORDER BY id")]

    def set_finished(self, participant_id: int) -> None:
        self._exec("UPDATE participants SET finished = ? WHERE id = ? AND finished IS NULL",
                   (time.time(), participant_id))

    def set_excluded(self, participant_id: int, excluded: bool) -> None:
        self._exec("UPDATE participants SET excluded = ? WHERE id = ?",
                   (int(excluded), participant_id))

    def withdraw(self, participant_id: int) -> None:
        """Delete the participant's answers, views and scores and their name and link
        parameters; the row stays (withdrawn) so the pseudonym is never reused."""
        with self.transaction():
            for table in ("answers", "views", "scores"):
                self._exec(f"DELETE FROM {table} WHERE participant_id = ?", (participant_id,))
            self._exec("UPDATE participants SET withdrawn = ?, name = '', params = '{}' "
                       "WHERE id = ?", (time.time(), participant_id))

    # -- invitations ---------------------------------------------------------------------
    def ensure_invitations(self, count: int) -> list[str]:
        """At least ``count`` invitation tokens (new ones random); all of them, oldest first."""
        with self.transaction():
            have = self._read("SELECT COUNT(*) FROM invitations")[0][0]
            for _ in range(count - have):
                self._exec("INSERT INTO invitations VALUES (?, ?)",
                           (secrets.token_urlsafe(18), time.time()))
        return [r[0] for r in self._read("SELECT token FROM invitations ORDER BY rowid")]

    def invitation_exists(self, token: str) -> bool:
        return bool(self._read("SELECT 1 FROM invitations WHERE token = ?", (token,)))

    # -- answers, views, scores ----------------------------------------------------------
    def add_answer(self, participant_id: int, plan_id: int, step: int, label: LabelPair
                   ) -> int:
        """Store a new revision of one step's answer (committed before returning); its
        revision number (1 = the first answer)."""
        with self.transaction():
            rev = self._read("SELECT COALESCE(MAX(revision), 0) FROM answers WHERE "
                             "participant_id = ? AND plan_id = ? AND step = ?",
                             (participant_id, plan_id, step))[0][0] + 1
            self._exec("INSERT INTO answers (participant_id, plan_id, step, revision, current, "
                       "next, answered) VALUES (?, ?, ?, ?, ?, ?, ?)",
                       (participant_id, plan_id, step, rev, json.dumps(sorted(label.current)),
                        json.dumps(sorted(label.next)), time.time()))
        return rev

    def add_view(self, participant_id: int, plan_id: int, step: int) -> None:
        """Record that a step (``N + 1``: the score page) was shown; the first time counts."""
        self._exec("INSERT INTO views VALUES (?, ?, ?, ?) ON CONFLICT DO NOTHING",
                   (participant_id, plan_id, step, time.time()))

    def save_score(self, participant_id: int, plan_id: int, score: int) -> None:
        self._exec("INSERT INTO scores VALUES (?, ?, ?, ?)",
                   (participant_id, plan_id, score, time.time()))

    def progress(self, participant_id: int) -> dict[int, Progress]:
        """plan id -> what is stored for one participant."""
        out: dict[int, Progress] = {}
        with self._lock:
            self._collect(out, "WHERE participant_id = ?", (participant_id,), by_plan=True)
        return {k[1]: v for k, v in out.items()}

    def all_progress(self) -> dict[tuple[int, int], Progress]:
        """(participant id, plan id) -> what is stored, for everyone."""
        out: dict[tuple[int, int], Progress] = {}
        with self._lock:
            self._collect(out, "", (), by_plan=True)
        return out

    def _collect(self, out: dict, where: str, params: Sequence, by_plan: bool) -> None:
        for a, p, s, rev, c, n, t in self._read(
                "SELECT participant_id, plan_id, step, revision, current, next, answered "
                f"FROM answers {where} ORDER BY revision", params):
            label = LabelPair(frozenset(json.loads(c)), frozenset(json.loads(n)))
            out.setdefault((a, p), Progress()).answers.setdefault(s, []).append(
                Answer(s, rev, label, t))
        for a, p, s, t in self._read(f"SELECT participant_id, plan_id, step, shown FROM views "
                                     f"{where}", params):
            out.setdefault((a, p), Progress()).views[s] = t
        for a, p, sc, t in self._read(f"SELECT participant_id, plan_id, score, scored FROM "
                                      f"scores {where}", params):
            prog = out.setdefault((a, p), Progress())
            prog.score, prog.scored = sc, t

    def answer_count(self) -> int:
        """Answers stored (every revision counts)."""
        return self._read("SELECT COUNT(*) FROM answers")[0][0]


def _changed_keys(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    return sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k)) or ["?"]


def _uri_path(p: Path) -> str:
    from urllib.parse import quote

    return quote(str(p.resolve()))

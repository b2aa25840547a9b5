"""SQLite storage: a real file in WAL mode; nothing acknowledged is lost on kill -9."""

from __future__ import annotations

import signal
import sqlite3
import threading
import time

import httpx
import pytest

from explicable.errors import InputError
from explicable.labelling.storage import Storage
from explicable.labels.pairs import START, pair
from explicable.labels.records import Record
from test_labelling_support import (
    BASE_PLAN,
    Client,
    process_server,
    rover_record,
    write_dataset,
)


def records(*ids: str) -> list[Record]:
    return [Record.from_json(rover_record(i)) for i in ids]


def test_schema_wal_answers_revisions_and_scores(tmp_path):
    db = tmp_path / "s.sqlite"
    st = Storage(db)
    st.bind(records("a", "b", "c"))
    assert [p.record.id for p in st.plans()] == ["a", "b", "c"]
    assert [p.position for p in st.plans()] == [0, 1, 2]
    pids = [p.id for p in st.plans()]
    ann = st.add_participant("Ada", {"PROLIFIC_PID": "x1"}, pids)
    other = st.add_participant("Ada", {}, pids[:1])
    assert ann.token != other.token and len(ann.token) >= 32 and ann.id != other.id
    assert (ann.pseudonym, other.pseudonym) == ("P001", "P002")
    assert st.participant_by_token(ann.token) == ann and st.participant_by_token("x") is None
    pid = pids[0]
    assert st.add_answer(ann.id, pid, 0, pair(START, "COLLECT")) == 1
    assert st.add_answer(ann.id, pid, 1, pair("COLLECT", "STORE")) == 1
    assert st.add_answer(ann.id, pid, 1, pair((), ())) == 2          # a revision is kept
    st.add_view(ann.id, pid, 1)
    st.save_score(ann.id, pid, 4)
    with pytest.raises(sqlite3.IntegrityError):
        st.save_score(ann.id, pid, 9)                                 # a score is final
    st.close()

    # a separate plain sqlite3 connection sees the committed data and WAL mode
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert con.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 3
    assert con.execute("SELECT score FROM scores").fetchall() == [(4,)]
    con.close()
    again = Storage(db, writable=False)
    prog = again.progress(ann.id)[pid]
    assert [a.label for a in prog.answers[1]] == [pair("COLLECT", "STORE"), pair()]
    assert prog.answers[1][0].answered <= prog.answers[1][1].answered
    assert prog.score == 4 and set(prog.views) == {1}
    assert again.participant(ann.id).params == {"PROLIFIC_PID": "x1"}


def test_a_database_is_bound_to_its_dataset(tmp_path):
    """Fault 6: a second start with other plans (another server, another dataset) is
    refused; the same plans are fine."""
    st = Storage(tmp_path / "s.sqlite")
    st.bind(records("a", "b"))
    st.close()
    again = Storage(tmp_path / "s.sqlite")
    again.bind(records("a", "b"))
    for other in (records("a"), records("a", "b", "c"),
                  [Record.from_json({**rover_record("a"), "plan": ["(navigate l0 l1)"]}),
                   *records("b")]):
        with pytest.raises(InputError, match="belongs to another dataset"):
            again.bind(other)
    with pytest.raises(InputError, match=r"design differs .*seed"):
        again.bind(records("a", "b"), {"seed": 4})


def test_missing_or_foreign_database(tmp_path):
    with pytest.raises(InputError, match="not found"):
        Storage(tmp_path / "none.sqlite", writable=False)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    for writable in (True, False):
        with pytest.raises(InputError, match="not a labelling database"):
            Storage(junk, writable=writable)
    assert junk.read_bytes() == b"this is not a database" * 100


def test_kill_9_loses_no_acknowledged_answer(tmp_path):
    """Answers stream in from 3 annotators; the server is killed with SIGKILL mid-stream;
    every answer that got a 200 is in the database afterwards."""
    plans = [rover_record(f"p{i}") for i in range(4)]
    data = write_dataset(tmp_path / "d.jsonl", plans)
    db = tmp_path / "kill.sqlite"
    acked: list[tuple[int, str, int, tuple[str, ...]]] = []
    lock = threading.Lock()
    with process_server(data, db) as (proc, url):
        clients = [Client(url, f"a{i}") for i in range(3)]
        stop = threading.Event()

        def work(c: Client, k: int) -> None:
            for _ in plans:
                try:
                    rid = c.get("/next").json()["plan"]["id"]
                except httpx.TransportError:
                    return
                for step in range(len(BASE_PLAN) + 1):
                    nxt = ["COLLECT", "STORE", "OBSERVE"][(step + k) % 3]
                    try:
                        r = c.answer(rid, step, [] if step == 0 else [nxt], [nxt])
                    except httpx.TransportError:
                        return
                    if r.status_code != 200:
                        return
                    with lock:
                        acked.append((c.id, rid, step, (nxt,)))
                    if stop.is_set():
                        return
                try:
                    c.post("/scores", {"plan": rid, "score": 5})
                except httpx.TransportError:
                    return

        threads = [threading.Thread(target=work, args=(c, k)) for k, c in enumerate(clients)]
        for t in threads:
            t.start()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with lock:
                if len(acked) >= 40:
                    break
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        stop.set()
        for t in threads:
            t.join(30)
        assert proc.returncode == -signal.SIGKILL
    assert len(acked) >= 40
    st = Storage(db, writable=False)
    ids = {p.record.id: p.id for p in st.plans()}
    stored = st.all_progress()
    for aid, rid, step, nxt in acked:
        got = stored[(aid, ids[rid])].answers[step]
        assert len(got) == 1 and got[0].label.next == frozenset(nxt)     # none twice
    # at most one unacknowledged answer in flight per client when the server died
    assert len(acked) <= st.answer_count() <= len(acked) + 3

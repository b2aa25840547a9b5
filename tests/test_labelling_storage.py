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
from test_labelling_support import Client, process_server, rover_record, write_dataset


def records(*ids: str) -> list[Record]:
    return [Record.from_json(rover_record(i)) for i in ids]


def test_schema_wal_answers_scores_and_revisions(tmp_path):
    db = tmp_path / "s.sqlite"
    st = Storage(db)
    assert st.load_plans(records("a", "b")) == 2
    assert st.load_plans(records("a", "b", "c")) == 1        # only the new one is added
    assert [p.record.id for p in st.plans()] == ["a", "b", "c"]
    assert [p.position for p in st.plans()] == [0, 1, 2]
    ann = st.add_annotator("Ada")
    other = st.add_annotator("Ada")
    assert ann.token != other.token and len(ann.token) >= 32 and ann.id != other.id
    assert st.annotator_by_token(ann.token) == ann and st.annotator_by_token("nope") is None
    pid = st.plans()[0].id
    st.save_answer(ann.id, pid, 0, pair(START, "COLLECT"))
    st.save_answer(ann.id, pid, 1, pair("COLLECT", "STORE"))
    st.save_answer(ann.id, pid, 1, pair((), ()))             # a revision replaces
    st.save_score(ann.id, pid, 4)
    st.save_score(ann.id, pid, 9)
    st.close()

    # a separate plain sqlite3 connection sees the committed data and WAL mode
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert con.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 2
    assert con.execute("SELECT score FROM scores").fetchall() == [(9,)]
    con.close()
    again = Storage(db, create=False)
    assert again.answers(ann.id, pid) == {0: pair(START, "COLLECT"), 1: pair()}
    assert again.score(ann.id, pid) == 9
    assert again.all_answers() == {(ann.id, pid): {0: pair(START, "COLLECT"), 1: pair()}}


def test_a_changed_plan_with_a_known_id_is_refused(tmp_path):
    st = Storage(tmp_path / "s.sqlite")
    st.load_plans(records("a"))
    changed = Record.from_json({**rover_record("a"), "plan": ["(navigate l0 l1)"]})
    with pytest.raises(InputError, match="differs from the plan"):
        st.load_plans([changed])


def test_missing_or_foreign_database(tmp_path):
    with pytest.raises(InputError, match="not found"):
        Storage(tmp_path / "none.sqlite", create=False)
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(InputError, match="not a usable labelling database"):
        Storage(junk)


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
            for plan in plans:
                for step in range(len(plan["plan"]) + 1):
                    nxt = ["COLLECT", "STORE", "OBSERVE"][(step + k) % 3]
                    try:
                        r = c.answer(plan["id"], step, [] if step == 0 else [nxt], [nxt])
                    except httpx.TransportError:
                        return
                    if r.status_code != 200:
                        return
                    with lock:
                        acked.append((c.id, plan["id"], step, (nxt,)))
                    if stop.is_set():
                        return
                try:
                    c.post("/scores", {"plan": plan["id"], "score": 5})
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
    st = Storage(db, create=False)
    ids = {p.record.id: p.id for p in st.plans()}
    stored = st.all_answers()
    for aid, rid, step, nxt in acked:
        got = stored[(aid, ids[rid])][step]
        assert got.next == frozenset(nxt)

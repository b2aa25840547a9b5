"""The labelling app against hostile or unlucky input (unpaired surrogates, control and bidi
characters in names, read-only and foreign databases, impossible paths, a second server,
answers after the next step, host headers, ports in use, withdrawal), each against a real
server on 127.0.0.1 and a real SQLite file."""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import sqlite3
import subprocess
import time
from pathlib import Path

import httpx
import pytest

from explicable.labelling.storage import Storage
from explicable.labelling.text import clean_name, printable
from test_labelling_support import (
    BASE_PLAN,
    EXE,
    Client,
    free_port,
    free_socket,
    process_server,
    rover_record,
    thread_server,
    write_dataset,
    write_study,
)

N = len(BASE_PLAN)


def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=timeout)


def one_error(res: subprocess.CompletedProcess, *words: str) -> str:
    assert res.returncode == 2, (res.returncode, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@contextlib.contextmanager
def read_only(folder: Path):
    """``folder`` seen through a read-only view: a read-only bind mount for root (whom
    file modes do not stop), file modes otherwise."""
    if os.geteuid() == 0:
        view = folder.parent / (folder.name + "-ro")
        view.mkdir()
        ok = subprocess.run(["mount", "--bind", str(folder), str(view)],
                            capture_output=True).returncode == 0 and subprocess.run(
            ["mount", "-o", "remount,bind,ro", str(view)], capture_output=True).returncode == 0
        if not ok:
            subprocess.run(["umount", str(view)], capture_output=True)
            pytest.skip("cannot make a read-only bind mount here")
        try:
            yield view
        finally:
            subprocess.run(["umount", str(view)], check=True)
            view.rmdir()
    else:
        modes = {p: p.stat().st_mode for p in [folder, *folder.iterdir()]}
        for p in modes:
            p.chmod(0o555 if p.is_dir() else 0o444)
        try:
            yield folder
        finally:
            for p, m in modes.items():
                p.chmod(m)


@pytest.fixture
def data(tmp_path) -> Path:
    return write_dataset(tmp_path / "plans.jsonl", [rover_record("p1"), rover_record("p2")])


@pytest.fixture
def served(tmp_path, data):
    with thread_server(data, tmp_path / "s.sqlite", write_study(tmp_path / "study.toml")) as url:
        yield url, tmp_path / "s.sqlite"


# -- fault 1: lone surrogates ---------------------------------------------------------------
def test_fault1_lone_surrogate_gets_422_and_the_connection_stays(served):
    url, _ = served
    with httpx.Client(base_url=url, timeout=10) as h:
        r = h.post("/api/join", content=b'{"name":"\\ud800x"}',
                   headers={"Content-Type": "application/json"})
        assert r.status_code == 422 and "lone surrogate" in r.json()["error"], r.text
        c = Client(url, "ok", http=h)                    # same connection still answers
        r = h.post(f"/api/annotators/{c.id}/answers",
                   headers={**c.headers, "Content-Type": "application/json"},
                   content=b'{"plan":"\\udfffp","step":0,"current":[],"next":["\\ud800"]}')
        assert r.status_code == 422 and "lone surrogate" in r.json()["error"], r.text
        r = c.http.get(f"/api/annotators/{c.id}/step?plan=%ED%A0%80&step=0", headers=c.headers)
        assert 400 <= r.status_code < 500


# -- fault 2: terminal injection --------------------------------------------------------------
BAD_NAMES = ["\u001b[31mRED\u001b]0;pwned\u0007", "nul\u0000byte", "evil\u202egnp.exe",
             "del\u007f", "c1\u009bx", "line\u2028break", "iso\u2066late"]


def test_fault2_control_escape_nul_and_bidi_names_are_refused(served):
    url, _ = served
    with httpx.Client(base_url=url, timeout=10) as h:
        for name in BAD_NAMES:
            r = h.post("/api/join", json={"name": name})
            assert r.status_code == 422, (name, r.text)
            assert "must not contain" in r.json()["error"]
        r = h.post("/api/join", json={"name": "  Zoë  Ñúñez 李  "})
        assert r.status_code == 201 and r.json()["name"] == "Zoë Ñúñez 李"


def test_fault2_stats_never_prints_raw_escapes(served):
    """Even a name stored raw (an old database) is printed escaped by `label stats`."""
    url, db = served
    Client(url, "fine")
    st = Storage(db)
    st.add_participant(BAD_NAMES[0] + BAD_NAMES[2], {"PROLIFIC_PID": "\u001b[2J"}, [])
    st.close()
    for args in (["label", "stats", "--db", str(db)], ["label", "stats", "--db", str(db),
                                                       "--json"]):
        res = run(*args)
        assert res.returncode == 0, res.stderr
        out = res.stdout
        assert not any(ch in out for ch in "\u001b\u0007\u0000\u202e"), repr(out)
    assert "\\u001b[31mRED" in run("label", "stats", "--db", str(db)).stdout
    assert printable("a\u202eb\u0000") == "a\\u202eb\\u0000"
    with pytest.raises(ValueError, match="control character"):
        clean_name("x\u001by", 80)


# -- faults 3, 4, 5: databases ----------------------------------------------------------------
def test_fault3_read_only_database_is_caught_at_start(tmp_path, data):
    folder = tmp_path / "dbs"
    folder.mkdir()
    st = Storage(folder / "ro.sqlite")
    st.close()
    with read_only(folder) as view:
        one_error(run("label", "serve", str(data), "--db", str(view / "ro.sqlite"),
                      "--port", str(free_port())), "read-only")
        # a new database in a read-only folder
        one_error(run("label", "serve", str(data), "--db", str(view / "new.sqlite"),
                      "--port", str(free_port())))


def test_fault3_port_checked_first_but_read_only_before_listening(tmp_path, data):
    """With a free port, a read-only database still fails before the URL is printed."""
    folder = tmp_path / "dbs"
    folder.mkdir()
    Storage(folder / "ro.sqlite").close()
    sock = free_socket()
    port = sock.getsockname()[1]
    sock.close()
    with read_only(folder) as view:
        res = run("label", "serve", str(data), "--db", str(view / "ro.sqlite"), "--port",
                  str(port), timeout=30)
    one_error(res, "read-only")
    assert "http://" not in res.stderr


def test_fault4_impossible_database_paths(tmp_path, data):
    for db in (str(data / "x.sqlite"), "/proc/x/y.sqlite", str(tmp_path)):
        one_error(run("label", "serve", str(data), "--db", db, "--port", str(free_port())))
        one_error(run("label", "stats", "--db", db))
        one_error(run("label", "export", "--db", db, "--out", str(tmp_path / "o.jsonl")))


def test_fault5_foreign_sqlite_files_are_never_modified(tmp_path, data):
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE notes (x TEXT)")
    con.execute("INSERT INTO notes VALUES ('mine')")
    con.commit()
    con.close()
    before = other.read_bytes()
    one_error(run("label", "stats", "--db", str(other)), "not a labelling database")
    one_error(run("label", "export", "--db", str(other), "--out", str(tmp_path / "o.jsonl")),
              "not a labelling database")
    one_error(run("label", "serve", str(data), "--db", str(other), "--port", str(free_port())),
              "not a labelling database")
    assert other.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["other.sqlite", "plans.jsonl"]
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    one_error(run("label", "stats", "--db", str(empty)), "empty file")
    one_error(run("label", "export", "--db", str(empty), "--out", str(tmp_path / "o.jsonl")))
    assert empty.stat().st_size == 0


def test_fault5_stats_and_export_work_read_only(tmp_path, served):
    url, db = served
    c = Client(url, "reader")
    rid = c.get("/next").json()["plan"]["id"]
    for step in range(N + 1):
        assert c.answer(rid, step, [] if step == 0 else ["COLLECT"], []).status_code == 200
    folder = tmp_path / "copy"
    folder.mkdir()
    # a consistent copy (the server still runs): SQLite's backup API
    src, dst = sqlite3.connect(db), sqlite3.connect(folder / "s.sqlite")
    src.backup(dst)
    dst.close()
    src.close()
    before = (folder / "s.sqlite").read_bytes()
    with read_only(folder) as view:
        res = run("label", "stats", "--db", str(view / "s.sqlite"), "--json")
        assert res.returncode == 0, res.stderr
        out = tmp_path / "out.jsonl"
        res = run("label", "export", "--db", str(view / "s.sqlite"), "--out", str(out))
        assert res.returncode == 0, res.stderr
        assert len(out.read_text().splitlines()) == 1
    assert (folder / "s.sqlite").read_bytes() == before
    assert sorted(os.listdir(folder)) == ["s.sqlite"]
    # the database as --out: it was replaced by the (empty) dataset, every answer lost
    db_copy = folder / "s.sqlite"
    for target in (db_copy, folder / "." / "s.sqlite"):
        one_error(run("label", "export", "--db", str(db_copy), "--out", str(target)),
                  "it is the input file")
    assert (folder / "s.sqlite").read_bytes() == before


# -- fault 6: one database, one dataset -------------------------------------------------------
def test_fault6_a_second_server_with_another_dataset_is_refused(tmp_path, data):
    other = write_dataset(tmp_path / "other.jsonl", [rover_record("p1"), rover_record("p3")])
    db = tmp_path / "one.sqlite"
    with process_server(data, db) as (proc, url):
        one_error(run("label", "serve", str(other), "--db", str(db), "--port", str(free_port())),
                  "belongs to another dataset")
        assert httpx.get(url + "/api/health").json()["plans"] == 2
    changed = write_study(tmp_path / "k.toml", "[assignment]\nannotators_per_plan = 2\n")
    one_error(run("label", "serve", str(data), "--db", str(db), "--study", str(changed),
                  "--port", str(free_port())), "design differs", "assignment")


# -- fault 7: hindsight, finished plans, second tab, history -----------------------------------
def test_fault7_answers_lock_once_the_next_step_is_shown(served):
    url, db = served
    c = Client(url, "locked")
    rid = c.get("/next").json()["plan"]["id"]
    assert c.answer(rid, 0, [], ["COLLECT"]).status_code == 200
    # after seeing action 1, step 0's "expected next" cannot change
    r = c.answer(rid, 0, [], ["STORE"])
    assert r.status_code == 409 and "locked" in r.json()["error"]
    v = c.get("/step", params={"plan": rid, "step": 0}).json()
    assert v["locked"] and v["answer"] == {"current": ["START"], "next": ["COLLECT"]}
    for step in range(1, N + 1):
        assert c.answer(rid, step, ["COLLECT"], ["COLLECT"]).status_code == 200
    # the score page shows nothing new: the last step may still be revised from it
    assert c.get("/next").json()["kind"] == "score"
    v = c.get("/step", params={"plan": rid, "step": N}).json()
    assert not v["locked"] and v["revision"] == 1
    r = c.answer(rid, N, ["STORE"], [], revision=1)
    assert r.status_code == 200 and r.json()["saved"]["revision"] == 2
    # a second tab that still shows revision 1 gets 409, not a silent overwrite
    r = c.answer(rid, N, ["OBSERVE"], [], revision=1)
    assert r.status_code == 409 and "answered meanwhile" in r.json()["error"]
    assert c.post("/scores", {"plan": rid, "score": 6}).status_code == 200
    # a finished, scored plan cannot change
    r = c.answer(rid, N, ["COLLECT"], [])
    assert r.status_code == 409 and "finished" in r.json()["error"]
    r = c.post("/scores", {"plan": rid, "score": 9})
    assert r.status_code == 409 and "finished" in r.json()["error"]
    # every change kept, with its time
    st = Storage(db, writable=False)
    pid = st.plan_by_record_id(rid).id
    revs = st.progress(c.id)[pid].answers[N]
    assert [sorted(a.label.current) for a in revs] == [["COLLECT"], ["STORE"]]
    assert revs[0].answered <= revs[1].answered <= time.time()
    assert st.progress(c.id)[pid].score == 6


# -- fault 8: the small ones (API side; the page's are in the browser test) -------------------
def test_fault8_head_host_header_and_join_cap(tmp_path, data):
    study = write_study(tmp_path / "cap.toml",
                        "[participants]\ncap = 2\njoins_per_minute = 3\n")
    with thread_server(data, tmp_path / "cap.sqlite", study) as url, \
            httpx.Client(base_url=url, timeout=10) as h:
        assert h.head("/").status_code == 200
        assert h.head("/admin").status_code == 200
        r = h.get("/", headers={"Host": "evil.example"})
        assert r.status_code == 400 and "Host header" in r.json()["error"]
        r = h.get("/api/study", headers={"Host": "evil.example:80"})
        assert r.status_code == 400
        assert h.get("/api/study", headers={"Host": "localhost:1"}).status_code == 200
        assert h.post("/api/join", json={"name": "a"}).status_code == 201
        assert h.post("/api/join", json={"name": "b"}).status_code == 201
        r = h.post("/api/join", json={"name": "c"})
        assert r.status_code == 409 and "full" in r.json()["error"]
        assert h.get("/api/study").json()["full"] is True
        r = h.post("/api/join", json={"name": "d"})
        assert r.status_code == 429 and "too many joins" in r.json()["error"]


def test_fault8_port_in_use_fails_before_the_database_is_created(tmp_path, data):
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(1)
    port = sock.getsockname()[1]
    try:
        res = run("label", "serve", str(data), "--db", str(tmp_path / "new.sqlite"), "--port",
                  str(port), timeout=30)
    finally:
        sock.close()
    one_error(res, f"cannot listen on 127.0.0.1:{port}")
    assert "http://" not in res.stderr
    assert not (tmp_path / "new.sqlite").exists()


def test_fault8_withdrawal_deletes_the_answers(served):
    url, db = served
    c = Client(url, "leaving")
    rid = c.get("/next").json()["plan"]["id"]
    for step in range(3):
        assert c.answer(rid, step, [] if step == 0 else ["STORE"], []).status_code == 200
    assert c.post("/withdraw", None).status_code == 200
    assert c.get("/next").status_code == 410
    st = Storage(db, writable=False)
    assert st.progress(c.id) == {}
    who = st.participant(c.id)
    assert who.withdrawn is not None and who.name == ""


def test_no_leftover_files(tmp_path):
    """The read-only helper cleans up after itself."""
    folder = tmp_path / "f"
    folder.mkdir()
    with contextlib.suppress(pytest.skip.Exception), read_only(folder):
        pass
    assert sorted(os.listdir(tmp_path)) == ["f"]
    shutil.rmtree(folder)

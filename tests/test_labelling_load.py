"""Load: 20 participants in parallel, 50 answers each, against a real server process on
127.0.0.1 that is killed with SIGKILL half-way and restarted on the same database; the
participants resume where the server says they are. Nothing is lost, nothing doubled."""

from __future__ import annotations

import random
import signal
import subprocess
import threading
import time

import httpx
import pytest

from explicable.labelling.export import export_records
from explicable.labelling.storage import Storage
from test_labelling_support import (
    EXE,
    TASKS,
    Client,
    free_port,
    rover_record,
    write_dataset,
)

N_ANNOTATORS, N_PLANS = 20, 5
PLAN = ["(observe l0)", "(navigate l0 l1)", "(load l1)", "(navigate l1 l2)", "(unload l2)",
        "(navigate l2 l5)", "(navigate l5 l4)", "(navigate l4 l3)", "(observe l3)"]


def label(aid: int, rid: str, step: int) -> tuple[list[str], list[str]]:
    """The answer participant ``aid`` gives to a step (the same on a retry)."""
    rng = random.Random(f"{aid}:{rid}:{step}")
    cur = [] if step == 0 else sorted(rng.sample(TASKS, rng.randrange(0, 3)))
    return cur, sorted(rng.sample(TASKS, rng.randrange(0, 2)))


def start(data, db, port: int) -> subprocess.Popen:
    proc = subprocess.Popen([str(EXE), "label", "serve", str(data), "--db", str(db),
                             "--port", str(port)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 30
    while True:
        if proc.poll() is not None:
            raise RuntimeError("server exited: " + proc.stderr.read().decode())
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code == 200:
                return proc
        except httpx.TransportError:
            pass
        assert time.monotonic() < deadline, "server did not start"
        time.sleep(0.05)


@pytest.mark.slow
def test_20_participants_x_50_answers_with_kill_9_and_restart(tmp_path):
    assert N_PLANS * (len(PLAN) + 1) == 50
    data = write_dataset(tmp_path / "d.jsonl",
                         [rover_record(f"p{i}", PLAN) for i in range(N_PLANS)])
    db = tmp_path / "load.sqlite"
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    errors: list[str] = []
    acked = [0]
    lock = threading.Lock()
    proc = start(data, db, port)
    clients = [Client(url, f"participant {i}") for i in range(N_ANNOTATORS)]
    barrier = threading.Barrier(N_ANNOTATORS + 1)

    def work(c: Client) -> None:
        barrier.wait()
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            try:
                v = c.get("/next").json()           # resume where the server says
                if v["kind"] == "done":
                    return
                rid = v["plan"]["id"]
                if v["kind"] == "score":
                    c.post("/scores", {"plan": rid, "score": 5})
                    continue
                cur, nxt = label(c.id, rid, v["step"])
                r = c.answer(rid, v["step"], cur, nxt)
            except httpx.TransportError:
                time.sleep(0.05)                    # the server is down: wait, resume
                continue
            if r.status_code == 200:
                with lock:
                    acked[0] += 1
            elif r.status_code != 409:
                with lock:
                    errors.append(r.text)
                return
        errors.append(f"participant {c.id} did not finish")

    threads = [threading.Thread(target=work, args=(c,)) for c in clients]
    for t in threads:
        t.start()
    t0 = time.monotonic()
    barrier.wait()
    while acked[0] < 400 and time.monotonic() - t0 < 120:
        time.sleep(0.002)
    proc.send_signal(signal.SIGKILL)                # mid-batch
    proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    killed_at = acked[0]
    proc.stderr.close()
    proc = start(data, db, port)
    try:
        for t in threads:
            t.join(300)
        elapsed = time.monotonic() - t0
    finally:
        proc.terminate()
        proc.wait(10)
        proc.stderr.close()
        for c in clients:
            c.http.close()
    assert not errors, errors[:3]
    assert 400 <= killed_at < 1000

    st = Storage(db, writable=False)
    assert st.answer_count() == N_ANNOTATORS * 50          # nothing lost, nothing doubled
    exported = export_records(st)
    assert len(exported) == N_ANNOTATORS * N_PLANS
    keys = [(r.source, r.extra["plan_id"]) for r in exported]
    assert len(set(keys)) == len(keys)
    ids = {p.pseudonym: p.id for p in st.participants()}
    for r in exported:
        aid = ids[r.source.removeprefix("human:")]
        assert r.extra["revisions"] == [1] * (len(PLAN) + 1)
        for step, lp in enumerate(r.labels):
            cur, nxt = label(aid, r.extra["plan_id"], step)
            assert sorted(lp.next) == nxt
            assert sorted(lp.current) == (["START"] if step == 0 else cur)
        assert r.score == 5
    print(f"1000 answers from 20 participants in {elapsed:.2f} s "
          f"(killed after {killed_at} acknowledged, restarted)")

"""Load: 20 annotators in parallel, 50 answers each, against a real server on 127.0.0.1."""

from __future__ import annotations

import random
import threading
import time

import httpx
import pytest

from explicable.labelling.export import export_records
from explicable.labelling.storage import Storage
from test_labelling_support import TASKS, Client, process_server, rover_record, write_dataset

N_ANNOTATORS, N_PLANS = 20, 5
PLAN = ["(observe l0)", "(navigate l0 l1)", "(load l1)", "(navigate l1 l2)", "(unload l2)",
        "(navigate l2 l5)", "(navigate l5 l4)", "(navigate l4 l3)", "(observe l3)"]


@pytest.mark.slow
def test_20_annotators_x_50_answers(tmp_path):
    assert N_PLANS * (len(PLAN) + 1) == 50
    data = write_dataset(tmp_path / "d.jsonl",
                         [rover_record(f"p{i}", PLAN) for i in range(N_PLANS)])
    db = tmp_path / "load.sqlite"
    sent: dict[tuple[int, str], list[tuple[list[str], list[str]]]] = {}
    errors: list[str] = []
    lock = threading.Lock()
    with process_server(data, db) as (_, url):
        clients = [Client(url, f"annotator {i}") for i in range(N_ANNOTATORS)]
        barrier = threading.Barrier(N_ANNOTATORS)

        def work(c: Client) -> None:
            rng = random.Random(c.id)
            barrier.wait()
            for i in range(N_PLANS):
                rid = c.get("/next").json()["plan"]["id"]   # each has their own order
                mine = []
                for step in range(len(PLAN) + 1):
                    cur = [] if step == 0 else rng.sample(TASKS, rng.randrange(0, 3))
                    nxt = rng.sample(TASKS, rng.randrange(0, 2))
                    r = c.answer(rid, step, cur, nxt)
                    if r.status_code != 200:
                        with lock:
                            errors.append(r.text)
                        return
                    mine.append((cur, nxt))
                with lock:
                    sent[(c.id, rid)] = mine
                if i < N_PLANS - 1:  # score to move on to the next plan
                    assert c.post("/scores", {"plan": rid, "score": rng.randint(1, 10)}
                                  ).status_code == 200

        t0 = time.monotonic()
        threads = [threading.Thread(target=work, args=(c,)) for c in clients]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120)
        elapsed = time.monotonic() - t0
        for c in clients:
            c.http.close()
    # a restart on the same database: everything is still there, nothing new is added
    with process_server(data, db) as (_, url):
        assert httpx.get(url + "/api/health").json()["plans"] == N_PLANS
    assert not errors, errors[:3]
    assert len(sent) == N_ANNOTATORS * N_PLANS
    st = Storage(db, writable=False)
    assert st.answer_count() == N_ANNOTATORS * 50
    exported = export_records(st)
    assert len(exported) == N_ANNOTATORS * N_PLANS
    keys = [(r.source, r.extra["plan_id"]) for r in exported]
    assert len(set(keys)) == len(keys)                       # none twice
    by_pseudonym = {a.pseudonym: a.id for a in st.participants()}
    total = 0
    for r in exported:
        aid = by_pseudonym[r.source.removeprefix("human:")]
        want = sent[(aid, r.extra["plan_id"])]
        assert [(sorted(lp.current), sorted(lp.next)) for lp in r.labels[1:]] == \
            [(sorted(c), sorted(n)) for c, n in want[1:]]
        total += len(r.labels)
    assert total == 1000
    print(f"1000 answers from 20 annotators in {elapsed:.2f} s")

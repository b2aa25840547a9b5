"""Shared pieces of the labelling tests: a tiny hand-made rover dataset, servers on
127.0.0.1 (in-process uvicorn on a free port, or the real ``explicable label serve``)."""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

EXE = Path(sys.executable).parent / "explicable"
W, H = 3, 2   # cells l{y*3+x}: l0 l1 l2 / l3 l4 l5
TASKS = ["COLLECT", "STORE", "OBSERVE"]


def cell(x: int, y: int) -> str:
    return f"l{y * W + x}"


def rover_problem(name: str) -> str:
    """Rover at (0,0); resource at (1,0); storage at (2,0); observe (0,1); hidden (2,1)."""
    cells = [cell(x, y) for y in range(H) for x in range(W)]
    adj = []
    for y in range(H):
        for x in range(W):
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if 0 <= x + dx < W and 0 <= y + dy < H:
                    adj.append(f"(adj {cell(x, y)} {cell(x + dx, y + dy)})")
    return (f"(define (problem {name}) (:domain rover)\n"
            f"  (:objects {' '.join(cells)} - cell)\n"
            f"  (:init (at l0) (visited l0) (resource-at l1) (storage-empty l2) {' '.join(adj)})\n"
            "  (:goal (and (stored l2) (observed l3) (visited l5))))\n")


#: a plan for G' (8 actions) and the labels the simulated human of spec 3.2 would give
BASE_PLAN = ["(navigate l0 l1)", "(load l1)", "(navigate l1 l2)", "(unload l2)",
             "(navigate l2 l5)", "(navigate l5 l4)", "(navigate l4 l3)", "(observe l3)"]


def rover_record(rid: str, plan: list[str] | None = None) -> dict:
    plan = BASE_PLAN if plan is None else plan
    return {"id": rid, "domain": "rover", "problem": rover_problem(rid.replace(":", "-")),
            "scenario": {"grid": [W, H], "rover": [0, 0], "resources": [[1, 0]],
                         "storages": [[2, 0]], "observations": [[0, 1]], "hidden": [[2, 1]]},
            "public_goal": ["(stored l2)", "(observed l3)"], "tasks": TASKS, "plan": plan,
            "source": "simulated", "score": None, "note": "kept"}


def blocks_record(rid: str, tasks: list[str] | None = None) -> dict:
    """Three light blocks on the table, a tower of 2 to build; pick-up a, stack a on b."""
    return {"id": rid, "domain": "blocks", "tasks": tasks or ["BUILD"],
            "problem": "(define (problem b) (:domain blocks-heavy) (:objects a b c - block "
                       "n1 n2 - num) (:init (handempty) (ontable a) (ontable b) "
                       "(ontable c) (clear a) (clear b) (clear c) (succ n1 n2) (bottom n1) "
                       "(top n2) (= (lift-cost a) 1) (= (lift-cost b) 1) "
                       "(= (lift-cost c) 1) (= (total-cost) 0)) "
                       "(:goal (tower-built)) (:metric minimize (total-cost)))",
            "plan": ["(pick-up a)", "(stack a b)"]}


MARKUP_RECORD = {"id": "markup", "domain": "custom.pddl", "tasks": ["A", "B"],
                 "plan": ["(<b>bold</b> x)", "(<img src=x onerror=window.pwned=1> y)"],
                 "public_goal": ["(<i>goal</i>)"]}


def write_dataset(path: Path, records: list[dict]) -> Path:
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return path


def free_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", 0))
    return sock


def free_port() -> int:
    with contextlib.closing(free_socket()) as s:
        return s.getsockname()[1]


@contextlib.contextmanager
def thread_server(dataset: Path, db: Path, study: Path | None = None, app_out: list | None = None):
    """The app in a uvicorn server in this process (a thread), on a free loopback port;
    ``study`` a study file (defaults without); the app is appended to ``app_out``."""
    import uvicorn

    from explicable.labelling.config import load_study
    from explicable.labelling.server import create_app

    app = create_app(dataset, db, load_study(study))
    if app_out is not None:
        app_out.append(app)
    sock = free_socket()
    config = uvicorn.Config(app, log_level="warning", access_log=False)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("server did not start")
        time.sleep(0.02)
    try:
        yield f"http://127.0.0.1:{sock.getsockname()[1]}"
    finally:
        server.should_exit = True
        thread.join(10)
        sock.close()


@contextlib.contextmanager
def process_server(dataset: Path, db: Path, *extra: str):
    """``explicable label serve`` as a real process on a free loopback port."""
    port = free_port()
    proc = subprocess.Popen([str(EXE), "label", "serve", str(dataset), "--db", str(db),
                             "--port", str(port), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 30
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError("server exited: " + proc.stderr.read().decode())
            try:
                if httpx.get(url + "/api/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("server did not start")
            time.sleep(0.05)
        yield proc, url
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        proc.stdout.close()
        proc.stderr.close()


class Client:
    """One annotator talking to the API."""

    def __init__(self, url: str, name: str | None, http: httpx.Client | None = None, **join):
        self.http = http or httpx.Client(base_url=url, timeout=30)
        body = {"name": name, **join} if name is not None else join
        r = self.http.post("/api/join", json=body)
        assert r.status_code == 201, r.text
        body = r.json()
        self.id, self.token = body["annotator"], body["token"]
        self.pseudonym = body["pseudonym"]
        self.headers = {"Authorization": f"Bearer {self.token}"}

    def get(self, path: str, **kw) -> httpx.Response:
        return self.http.get(f"/api/annotators/{self.id}{path}", headers=self.headers, **kw)

    def post(self, path: str, body, **kw) -> httpx.Response:
        return self.http.post(f"/api/annotators/{self.id}{path}", headers=self.headers,
                              json=body, **kw)

    def answer(self, plan: str, step: int, current: list[str], next_: list[str], **kw):
        return self.post("/answers", {"plan": plan, "step": step, "current": current,
                                      "next": next_, **kw})


DATASET_ORDER = 'title = "test"\n[assignment]\norder = "dataset"\n'


def write_study(path: Path, text: str = DATASET_ORDER) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_the_hand_made_plan_runs_in_its_problem(tmp_path):
    """The fixture itself: the plan is valid and reaches G' in the rover domain."""
    from explicable.domains import domain_text
    from explicable.model.ground import ground_texts
    from explicable.model.simulate import validate

    task = ground_texts(domain_text("rover"), rover_problem("p"))
    result = validate(task, BASE_PLAN)
    assert result.valid and result.cost == 8
    with pytest.raises(AssertionError):
        assert validate(task, BASE_PLAN[:-1]).valid

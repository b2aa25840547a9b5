"""The labelling API against a real uvicorn server on 127.0.0.1 (httpx)."""

from __future__ import annotations

import json
import socket

import httpx
import pytest

from explicable.labelling.export import export_records
from explicable.labelling.server import MAX_BODY
from explicable.labelling.storage import Storage
from explicable.labels.pairs import START, pair
from test_labelling_support import (
    BASE_PLAN,
    MARKUP_RECORD,
    Client,
    rover_record,
    thread_server,
    write_dataset,
    write_study,
)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("api")
    data = write_dataset(tmp / "plans.jsonl", [rover_record("p1"), rover_record("p2"),
                                               MARKUP_RECORD])
    db = tmp / "answers.sqlite"
    with thread_server(data, db, write_study(tmp / "study.toml")) as url:
        yield url, db


@pytest.fixture
def client(server):
    url, _ = server
    c = Client(url, "tester")
    yield c
    c.http.close()


def test_step_views_show_the_state_and_never_future_actions(client):
    view = client.get("/next").json()
    assert view["kind"] == "step" and view["step"] == 0 and view["plan"]["id"] == "p1"
    assert view["action"] is None and view["previous_actions"] == [] and view["before"] is None
    after = view["after"]
    assert after["atoms"] == ["(at l0)", "(resource-at l1)", "(storage-empty l2)"]
    d = after["drawing"]
    assert d["kind"] == "rover" and (d["width"], d["height"]) == (3, 2)
    assert d["rover"] == [0, 0] and d["resources"] == [[1, 0]] and not d["loaded"]
    assert d["storages"] == [{"cell": [2, 0], "full": False}]
    assert d["observations"] == [{"cell": [0, 1], "done": False}]
    text = json.dumps(view)
    for action in BASE_PLAN:
        assert action not in text
    assert "hidden" not in text and "(visited l5)" not in text  # G' stays unknown

    plan = BASE_PLAN
    for step in range(0, 4):
        r = client.answer("p1", step, [] if step == 0 else ["COLLECT"], ["STORE"])
        assert r.status_code == 200, r.text
        nxt = r.json()["next"]
        assert nxt["step"] == step + 1
        assert nxt["action"] == plan[step] and nxt["previous_actions"] == plan[:step]
        assert all(a not in json.dumps(nxt) for a in plan[step + 1:])
    # after (load l1) the rover carries the resource; after (unload l2) the storage is full
    v2 = client.get("/step", params={"plan": "p1", "step": 2}).json()
    assert v2["after"]["drawing"]["loaded"] and v2["after"]["drawing"]["resources"] == []
    v4 = client.get("/next").json()
    assert v4["step"] == 4 and "(stored l2)" in v4["after"]["atoms"]
    assert v4["after"]["drawing"]["storages"] == [{"cell": [2, 0], "full": True}]
    assert v4["answer"] is None and v2["answer"] == {"current": ["COLLECT"], "next": ["STORE"]}


def test_full_plan_score_resume_and_export(server):
    url, db = server
    c = Client(url, "full")
    labels = [([], ["COLLECT"]), (["COLLECT"], ["COLLECT"]), (["COLLECT"], ["STORE"]),
              (["STORE"], ["STORE"]), (["STORE"], ["OBSERVE"]), ([], []),
              (["OBSERVE"], ["OBSERVE"]), (["OBSERVE"], ["OBSERVE"]), (["OBSERVE"], [])]
    assert len(labels) == len(BASE_PLAN) + 1
    for step, (cur, nxt) in enumerate(labels):
        if step == 5:  # "reload the page": a fresh client with the same token resumes
            c2 = httpx.Client(base_url=url, timeout=30)
            v = c2.get(f"/api/annotators/{c.id}/next", headers=c.headers).json()
            assert v["kind"] == "step" and v["step"] == 5
            c2.close()
        assert c.answer("p1", step, cur, nxt).status_code == 200
    # step 1 is locked (step 2 was shown); the last step may be revised from the score page
    r = c.answer("p1", 1, ["COLLECT", "STORE"], ["STORE"])
    assert r.status_code == 409 and "locked" in r.json()["error"]
    v = c.get("/next").json()
    assert v["kind"] == "score"
    assert c.answer("p1", 8, ["OBSERVE", "STORE"], []).status_code == 200
    v = c.get("/next").json()
    assert v["kind"] == "score" and v["actions"] == BASE_PLAN
    r = c.post("/scores", {"plan": "p1", "score": 7})
    assert r.status_code == 200 and r.json()["next"]["plan"]["id"] == "p2"
    assert r.json()["next"]["progress"]["plans_done"] == 1

    mine = [x for x in export_records(Storage(db, writable=False))
            if x.source == f"human:{c.pseudonym}"]
    assert len(mine) == 1
    rec = mine[0]
    assert rec.id == f"p1:human:{c.pseudonym}" and rec.score == 7 and rec.plan == BASE_PLAN
    assert rec.extra["plan_id"] == "p1" and rec.extra["annotator"] == c.pseudonym
    assert "name" not in rec.extra and rec.extra["revisions"] == [1] * 8 + [2]
    assert rec.extra["note"] == "kept"
    expected = [pair(START, labels[0][1])] + [pair(cu, nx) for cu, nx in labels[1:]]
    expected[8] = pair(["OBSERVE", "STORE"], [])
    assert rec.labels == expected


def err(r: httpx.Response, status: int, words: str) -> None:
    assert r.status_code == status, (r.status_code, r.text)
    assert words in r.json()["error"], r.json()


def test_bad_requests_get_clear_4xx(server, client):
    url, _ = server
    other = Client(url, "other")
    err(client.answer("p1", 0, [], ["FLY"]), 422, "unknown task 'FLY'")
    err(client.answer("p1", 0, ["COLLECT"], []), 422, "step 0 is the start")
    err(client.answer("p1", 9, [], []), 422, "step 9 out of range")
    err(client.answer("p1", -1, [], []), 422, "out of range")
    err(client.answer("p1", 2, [], []), 409, "step 2 is not open yet: answer step 0")
    err(client.answer("p2", 0, [], []), 409, "finish plan 'p1' first")
    err(client.answer("nope", 0, [], []), 404, "unknown plan 'nope'")
    err(client.answer("p1", 0, [], ["STORE", "STORE"]), 422, "listed twice")
    err(client.get("/step", params={"plan": "p1", "step": 1}), 409, "not open yet")
    err(client.post("/scores", {"plan": "p1", "score": 5}), 409, "not fully labelled")
    # tokens
    h = client.http
    err(h.post(f"/api/annotators/{client.id}/answers", headers=other.headers,
               json={"plan": "p1", "step": 0, "current": [], "next": []}), 403,
        "belongs to another annotator")
    err(h.get(f"/api/annotators/{client.id}/next"), 401, "missing token")
    err(h.get(f"/api/annotators/{client.id}/next", headers={"Authorization": "Bearer x"}),
        401, "unknown token")
    # bodies
    path = f"/api/annotators/{client.id}/answers"
    hdr = {**client.headers, "Content-Type": "application/json"}
    err(h.post(path, headers=hdr, content=b'{"plan": "p1", "step": '), 400, "malformed JSON")
    err(h.post(path, headers=hdr, content=b"[1, 2]"), 422, "invalid request")
    err(client.post("/answers", {"plan": "p1", "step": "0", "current": [], "next": []}), 422,
        "step")
    err(client.post("/answers", {"plan": "p1", "step": 0, "current": [], "next": [],
                                 "extra": 1}), 422, "extra")
    err(client.post("/answers", {"plan": "p1", "step": 0, "current": []}), 422, "next")
    err(client.post("/answers", {"plan": "p1", "step": 0, "current": "STORE", "next": []}),
        422, "current")
    big = {"plan": "p1", "step": 0, "current": [], "next": ["X" * (MAX_BODY + 10)]}
    err(client.post("/answers", big), 413, "larger than")
    err(h.post("/api/join", json={"name": "  "}), 422, "must not be empty")
    err(h.post("/api/join", json={"name": "x" * 81}), 422, "longer than 80")
    err(h.post("/api/join", json={"name": 5}), 422, "name")
    err(h.get("/api/nothing"), 404, "Not Found")
    err(h.delete("/api/join"), 405, "Method Not Allowed")
    other.http.close()


def test_chunked_oversized_body_is_refused(server, client):
    """A body without Content-Length, streamed in chunks, is cut off at the limit."""
    url, _ = server
    host, port = url.removeprefix("http://").split(":")
    chunk = b"x" * 4096
    with socket.create_connection((host, int(port)), timeout=10) as s:
        s.sendall((f"POST /api/annotators/{client.id}/answers HTTP/1.1\r\nHost: {host}\r\n"
                   f"Authorization: Bearer {client.token}\r\n"
                   "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
                   ).encode())
        try:
            for _ in range(MAX_BODY // len(chunk) + 2):
                s.sendall(b"%x\r\n%s\r\n" % (len(chunk), chunk))
            s.sendall(b"0\r\n\r\n")
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server answered early and closed: fine, read its answer
        reply = s.recv(4096).decode()
    assert reply.startswith("HTTP/1.1 413")


def test_markup_in_actions_is_plain_data(server, client):
    """The API returns action names verbatim (JSON); the page inserts them as text."""
    # walk p1 and p2 to reach the markup plan
    for plan in ("p1", "p2"):
        for step in range(len(BASE_PLAN) + 1):
            assert client.answer(plan, step, [] if step == 0 else ["COLLECT"], []).status_code \
                == 200
        assert client.post("/scores", {"plan": plan, "score": 5}).status_code == 200
    v = client.get("/next").json()
    assert v["plan"]["id"] == "markup" and v["after"] == {"atoms": None,
                                                          "drawing": {"kind": "none"},
                                                          "description": ""}
    r = client.answer("markup", 0, [], ["A"])
    assert r.json()["next"]["action"] == "(<b>bold</b> x)"
    assert r.headers["content-type"] == "application/json"


def test_openapi_docs_and_page(server):
    url, _ = server
    with httpx.Client(base_url=url) as h:
        spec = h.get("/openapi.json").json()
        assert {"/api/join", "/api/annotators/{annotator_id}/answers",
                "/api/annotators/{annotator_id}/scores",
                "/api/annotators/{annotator_id}/next"} <= set(spec["paths"])
        assert "swagger" in h.get("/docs").text.lower()
        page = h.get("/")
        assert page.status_code == 200 and "/static/app.js" in page.text
        assert "textContent" in h.get("/static/app.js").text
        assert "innerHTML" not in h.get("/static/app.js").text
        assert h.get("/static/style.css").status_code == 200

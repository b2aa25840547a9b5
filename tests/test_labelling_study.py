"""The study file and what it sets up: checked keys, pages, sentences, participants,
assignment, quality flags, the export's choices and the admin API (real server, real
SQLite file)."""

from __future__ import annotations

import collections
import subprocess
import time

import httpx
import pytest

from explicable.errors import InputError
from explicable.labelling.config import load_study, render_markdown
from explicable.labelling.export import Settings, export_records, study_stats
from explicable.labelling.storage import Storage
from test_labelling_support import (
    BASE_PLAN,
    EXE,
    Client,
    free_port,
    rover_record,
    thread_server,
    write_dataset,
    write_study,
)

N = len(BASE_PLAN)


def finish(c: Client, rid: str, current=("COLLECT",), nxt=(), score: int = 5) -> None:
    for step in range(N + 1):
        r = c.answer(rid, step, [] if step == 0 else list(current), list(nxt))
        assert r.status_code == 200, r.text
    assert c.post("/scores", {"plan": rid, "score": score}).status_code == 200


@pytest.mark.parametrize("text, words", [
    ("seed = 'x'", "seed: expected an integer"),
    ("[assignment]\nannotators_per_plan = 'three'", "assignment.annotators_per_plan: expected an integer"),
    ("[assignment]\norder = 'shuffled'", "assignment.order: expected one of"),
    ("[participants]\ncap = 0", "participants.cap: must be at least 1"),
    ("[participants]\nmode = 'invite'", "participants.invitations: mode 'invite' needs"),
    ("[participant]\ncap = 3", "participant: unknown key"),
    ("[export]\nanswer = 'middle'", "export.answer: expected one of"),
    ("[completion]\nredirect = 'javascript:alert(1)'", "completion.redirect: expected an http(s) URL"),
    ("[actions]\nnavigate = 'drive {from'", "actions.navigate: bad template"),
    ("[[attention]]\nplan = 'p1'", "attention[0].step: missing"),
    ("[[attention]]\nplan = 'p1'\nstep = 1\ncolour = 'red'", "attention[0].colour: unknown key"),
    ("[pages]\nconsent_file = 'missing.md'", "pages.consent_file: cannot read"),
    ("title = ", "not valid TOML"),
    # TOML's nan and inf: accepted, then every participant's study page was a 500
    ("[estimate]\nseconds_per_step = inf", "estimate.seconds_per_step: expected a finite number"),
    ("[quality]\nmin_seconds_per_step = nan", "quality.min_seconds_per_step: expected a finite"),
])
def test_study_file_errors_name_the_key(tmp_path, text, words):
    with pytest.raises(InputError, match=None) as exc:
        load_study(write_study(tmp_path / "s.toml", text))
    assert words in exc.value.format(), exc.value.format()
    assert exc.value.format().startswith(str(tmp_path / "s.toml"))


def test_study_file_errors_that_need_the_plans(tmp_path):
    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1")])
    cases = [("[actions]\nfly = 'fly to {to}'", "actions.fly: no domain of the plans has the action 'fly'"),
             ("[actions]\nnavigate = 'drive to {where}'", "placeholder {where} is not a parameter"),
             ("[goals]\nstored = 'stored at {0} {1}'", "goals.stored: placeholder {1} is not"),
             ("[[attention]]\nplan = 'p9'\nstep = 1\nnext = []", "attention[0].plan: no plan 'p9'"),
             ("[[attention]]\nplan = 'p1'\nstep = 99\nnext = []", "attention[0].step: plan 'p1' has steps 0..8"),
             ("[[attention]]\nplan = 'p1'\nstep = 1\nnext = ['FLY']", "attention[0].next: 'FLY' is not a task")]
    for i, (text, words) in enumerate(cases):
        study = write_study(tmp_path / f"s{i}.toml", text)
        res = subprocess.run([str(EXE), "label", "serve", str(data), "--db",
                              str(tmp_path / f"x{i}.sqlite"), "--study", str(study), "--port",
                              str(free_port())], capture_output=True, text=True, timeout=60)
        assert res.returncode == 2, res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and words in lines[0], (words, res.stderr)


def test_templates_over_two_domains(tmp_path):
    """Each template needs its schema in some plan's domain, not in all of them."""
    from test_labelling_support import blocks_record

    data = write_dataset(tmp_path / "d.jsonl", [rover_record("r"), blocks_record("b")])
    study = write_study(tmp_path / "s.toml", "[actions]\nnavigate = 'drive from {from} to "
                                             "{to}'\npick-up = 'lift {b}'\n")
    with thread_server(data, tmp_path / "x.sqlite", study) as url:
        c = Client(url, "two")
        v = c.get("/next").json()
        c.answer(v["plan"]["id"], 0, [], [])
        v = c.get("/next").json()
        assert v["action_text"] in ("drive from l0 to l1", "lift a")


def test_markdown_is_rendered_with_html_escaped():
    out = render_markdown("# Hi\n\n**bold** <script>x()</script> <b>b</b> "
                          "[a](javascript:alert(1)) [ok](https://example.org)")
    assert "<h1>Hi</h1>" in out and "<strong>bold</strong>" in out
    assert "<script>" not in out and "&lt;script&gt;" in out and "<b>" not in out
    assert 'href="javascript' not in out                    # the link is dropped
    assert 'href="https://example.org"' in out


STUDY = """
title = "T"
seed = 11
[pages]
consent = "Please **read** this."
[tasks]
COLLECT = "bring a resource to a storage"
[actions]
navigate = "drive from {from} to {to}"
load = "pick up the resource at {0}"
[goals]
stored = "a resource is stored at {l}"
[participants]
url_parameters = ["PROLIFIC_PID", "STUDY_ID", "SESSION_ID"]
[assignment]
annotators_per_plan = 2
plans_per_participant = 2
[[attention]]
plan = "gold"
step = 1
current = ["COLLECT"]
instruction = "Tick COLLECT here."
[quality]
min_seconds_per_step = 0.1
same_answer_steps = 5
[completion]
code = "XYZ"
[export]
answer = "first"
"""


@pytest.fixture
def study_server(tmp_path):
    plans = [rover_record(f"p{i}") for i in range(4)] + [rover_record("gold")]
    data = write_dataset(tmp_path / "d.jsonl", plans)
    apps: list = []
    db = tmp_path / "s.sqlite"
    with thread_server(data, db, write_study(tmp_path / "s.toml", STUDY), apps) as url:
        yield url, db, apps[0]


def test_pages_sentences_and_estimate(study_server):
    url, _, _ = study_server
    info = httpx.get(url + "/api/study").json()
    assert info["consent"] == "<p>Please <strong>read</strong> this.</p>\n"
    assert {"name": "COLLECT", "words": "bring a resource to a storage"} in info["tasks"]
    # 3 plans (2 + the gold one) of 9 steps at 10 s, plus 20 s a plan: 5.5 minutes
    assert info["plans"] == 2 and info["minutes"] == round((2 * (9 * 10 + 20)) / 60)
    c = Client(url, "Ann", params={"PROLIFIC_PID": "pp1", "STUDY_ID": "st", "junk": "x"})
    v = c.get("/next").json()
    rid = v["plan"]["id"]
    assert v["plan"]["goal_text"] == ["a resource is stored at l2", None]
    assert v["plan"]["task_words"]["COLLECT"] == "bring a resource to a storage"
    assert c.answer(rid, 0, [], ["COLLECT"]).status_code == 200
    v = c.get("/next").json()
    assert v["action_text"] == "drive from l0 to l1"
    assert v["changes"]["added"] == [{"atom": "(at l1)", "text": None},
                                     {"atom": "(visited l1)", "text": None}]
    assert v["after"]["description"].startswith("A grid of 3 by 2 cells. The rover is at l1.")
    assert c.answer(rid, 1, ["COLLECT"], []).status_code == 200
    v = c.get("/next").json()
    assert v["action_text"] == "pick up the resource at l1"


def test_assignment_is_balanced_seeded_and_full_at_k(study_server):
    url, db, _ = study_server
    people = [Client(url, f"a{i}") for i in range(4)]
    st = Storage(db, writable=False)
    ids = {p.id: p.record.id for p in st.plans()}
    orders = [[ids[i] for i in st.participant(c.id).plans] for c in people]
    counts = collections.Counter(r for o in orders for r in o if r != "gold")
    assert sorted(counts.values()) == [2, 2, 2, 2]          # 4 people x 2 plans, k = 2
    assert all("gold" in o and len(o) == 3 for o in orders)  # the attention plan for all
    assert len({tuple(o) for o in orders}) > 1               # orders differ
    r = httpx.post(url + "/api/join", json={"name": "late"})
    assert r.status_code == 409 and "full" in r.json()["error"]
    # a withdrawal frees the plans again
    assert people[0].post("/withdraw", None).status_code == 200
    late = Client(url, "late")
    got = [ids[i] for i in Storage(db, writable=False).participant(late.id).plans]
    assert sorted(r for r in got if r != "gold") == sorted(r for r in orders[0] if r != "gold")


def test_same_seed_same_assignment(tmp_path):
    plans = [rover_record(f"p{i}") for i in range(4)] + [rover_record("gold")]
    data = write_dataset(tmp_path / "d.jsonl", plans)
    study = write_study(tmp_path / "s.toml", STUDY)
    runs = []
    for k in range(2):
        with thread_server(data, tmp_path / f"{k}.sqlite", study) as url:
            cs = [Client(url, f"a{i}") for i in range(3)]
            st = Storage(tmp_path / f"{k}.sqlite", writable=False)
            runs.append([st.participant(c.id).plans for c in cs])
    assert runs[0] == runs[1]


def test_quality_flags_first_or_last_answer_and_admin(study_server):
    url, db, app = study_server
    token = app.state.admin_token
    good, fast = Client(url, "good"), Client(url, "fast")
    for c in (good, fast):
        for _ in range(3):
            v = c.get("/next").json()
            rid = v["plan"]["id"]
            for step in range(N + 1):
                if c is good:
                    time.sleep(0.15)
                cur = ["COLLECT"] if (c is good and step % 2) or c is fast else ["STORE"]
                if c is good and rid == "gold" and step == 1:
                    cur = ["COLLECT"]
                if c is fast and rid == "gold" and step == 1:
                    cur = ["STORE"]                      # fails the attention check
                assert c.answer(rid, step, [] if step == 0 else cur,
                                []).status_code == 200
            # revise the last step from the score page: first vs last answer
            assert c.answer(rid, N, ["OBSERVE"], []).status_code == 200
            assert c.post("/scores", {"plan": rid, "score": 4}).status_code == 200
    done = good.get("/next").json()
    assert done["kind"] == "done" and done["completion"]["code"] == "XYZ"
    st = Storage(db, writable=False)
    stats = {a["pseudonym"]: a for a in study_stats(st)["annotators"]}
    assert stats[fast.pseudonym]["flags"] == ["too-fast", "attention"]
    assert stats[good.pseudonym]["flags"] == []
    assert stats[good.pseudonym]["attention_passed"] == 1
    assert "attention" not in stats[good.pseudonym]["flags"]
    first = export_records(st)                                  # the study file: first
    assert all(r.labels[N].current != frozenset({"OBSERVE"}) for r in first)
    assert all(r.extra["revisions"][N] == 2 for r in first)
    last = export_records(st, Settings.of(st, answer="last"))
    assert all(r.labels[N].current == frozenset({"OBSERVE"}) for r in last)
    assert all("name" not in r.extra for r in first)
    named = export_records(st, Settings.of(st, names=True, parameters=True))
    assert {r.extra["name"] for r in named} == {"good", "fast"}

    # admin API: token needed; progress, exclusion, export
    with httpx.Client(base_url=url, timeout=10) as h:
        assert h.get("/api/admin/progress").status_code == 401
        assert h.get("/api/admin/progress",
                     headers={"Authorization": "Bearer nope"}).status_code == 403
        auth = {"Authorization": f"Bearer {token}"}
        prog = h.get("/api/admin/progress", headers=auth).json()
        assert {p["id"]: p["labelled"] for p in prog["per_plan"]}["gold"] == 2
        r = h.post(f"/api/admin/participants/{fast.id}", headers=auth, json={"excluded": True})
        assert r.status_code == 200
        for pid in (2**63, -2**70):  # no SQLite integer: it was a 500 (OverflowError)
            r = h.post(f"/api/admin/participants/{pid}", headers=auth, json={"excluded": True})
            assert r.status_code == 404 and r.json()["error"] == f"no participant {pid}"
        text = h.get("/api/admin/export", headers=auth).text
        assert text.count("\n") == 3 and fast.pseudonym not in text
        assert h.get("/api/admin/export?answer=sideways", headers=auth).status_code == 422


def test_invitations_and_link_parameters(tmp_path):
    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1")])
    study = write_study(tmp_path / "s.toml",
                        "[participants]\nmode = 'invite'\ninvitations = 2\nask_name = false\n"
                        "url_parameters = ['PROLIFIC_PID', 'cohort']\n")
    apps: list = []
    with thread_server(data, tmp_path / "i.sqlite", study, apps) as url, \
            httpx.Client(base_url=url, timeout=10) as h:
        auth = {"Authorization": f"Bearer {apps[0].state.admin_token}"}
        links = h.get("/api/admin/invitations", headers=auth).json()["invitations"]
        assert len(links) == 2 and not any(i["used"] for i in links)
        assert h.post("/api/join", json={}).status_code == 403
        assert h.post("/api/join", json={"invitation": "guess"}).status_code == 403
        r = h.post("/api/join", json={"invitation": links[0]["token"],
                                      "params": {"PROLIFIC_PID": "abc", "cohort": "b",
                                                 "other": "x"}})
        assert r.status_code == 201 and not r.json()["resumed"]
        again = h.post("/api/join", json={"invitation": links[0]["token"]}).json()
        assert again["resumed"] and again["annotator"] == r.json()["annotator"]
        who = Storage(tmp_path / "i.sqlite", writable=False).participant(r.json()["annotator"])
        assert who.params == {"PROLIFIC_PID": "abc", "cohort": "b"}
        assert h.get("/api/admin/invitations", headers=auth).json()["invitations"][0]["used"]


def test_serve_prints_the_admin_link(tmp_path):
    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1")])
    port = free_port()
    proc = subprocess.Popen([str(EXE), "label", "serve", str(data), "--db",
                             str(tmp_path / "a.sqlite"), "--port", str(port)],
                            stderr=subprocess.PIPE, text=True)
    try:
        lines = [proc.stderr.readline() for _ in range(3)]
        admin = next(line for line in lines if line.startswith("admin"))
        link = admin.split()[-1]
        assert link.startswith(f"http://127.0.0.1:{port}/admin#")
        token = link.split("#", 1)[1]
        deadline = time.monotonic() + 20
        while True:
            try:
                r = httpx.get(f"http://127.0.0.1:{port}/api/admin/progress",
                              headers={"Authorization": f"Bearer {token}"})
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline
                time.sleep(0.05)
        assert r.status_code == 200 and r.json()["plans"] == 1
    finally:
        proc.terminate()
        proc.wait(10)
        proc.stderr.close()


def test_a_plan_that_does_not_run_is_named_once_at_its_line(tmp_path):
    """The record's prefix was doubled ("record 'p2': record p2: step 1: ...")."""
    from explicable.labelling.study import Study

    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1"),
                                                rover_record("p2", ["(fly l0 l1)"])])
    with pytest.raises(InputError) as exc:
        Study.open(data, tmp_path / "x.sqlite")
    assert exc.value.format().startswith(f"{data}:2: record 'p2': step 1: unknown action 'fly'")

"""`explicable records` and `explicable judge`: plan files as records, the public goal by
atom, predicate or file, task vocabularies inferred or given by atom patterns, and plan
files judged by the model-based human beside a model's prediction."""

from __future__ import annotations

import json

import pytest

from explicable.cli import main
from explicable.labels.records import read_dataset

DOMAIN = """(define (domain courier) (:requirements :strips :typing)
  (:types thing place)
  (:predicates (at ?t - thing ?p - place) (link ?a ?b - place) (carrying ?t - thing)
               (empty ?r - thing) (robot ?r - thing))
  (:action move :parameters (?r - thing ?a ?b - place)
    :precondition (and (robot ?r) (at ?r ?a) (link ?a ?b))
    :effect (and (not (at ?r ?a)) (at ?r ?b)))
  (:action pick :parameters (?r ?t - thing ?p - place)
    :precondition (and (robot ?r) (at ?r ?p) (at ?t ?p) (empty ?r))
    :effect (and (not (at ?t ?p)) (not (empty ?r)) (carrying ?t)))
  (:action drop :parameters (?r ?t - thing ?p - place)
    :precondition (and (robot ?r) (at ?r ?p) (carrying ?t))
    :effect (and (not (carrying ?t)) (empty ?r) (at ?t ?p))))
"""


def problem(package: str = "pkg1") -> str:
    return f"""(define (problem line) (:domain courier)
  (:objects robot1 {package} - thing a b c - place)
  (:init (robot robot1) (empty robot1) (at robot1 a) (at {package} a)
         (link a b) (link b a) (link b c) (link c b))
  (:goal (and (at {package} c) (at robot1 b))))
"""


DIRECT = ["(pick robot1 pkg1 a)", "(move robot1 a b)", "(move robot1 b c)",
          "(drop robot1 pkg1 c)", "(move robot1 c b)"]
# a first step away and back: the human cannot explain the step away (distance 5 -> 6)
DETOUR = ["(move robot1 a b)", "(move robot1 b a)", *DIRECT]
PATTERNS = ["--task", "(at pkg* *)=DELIVER", "--task", "(at robot? *)=PARK"]


@pytest.fixture
def files(tmp_path):
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(problem())
    (tmp_path / "p2.pddl").write_text(problem("pkg2"))
    (tmp_path / "direct.plan").write_text("\n".join(DIRECT) + "\n")
    # Fast Downward's sas_plan: lower case, a cost comment
    (tmp_path / "sas_plan").write_text("\n".join(DETOUR) + "\n; cost = 7 (unit cost)\n")
    (tmp_path / "p2.plan").write_text("\n".join(DIRECT).replace("pkg1", "pkg2") + "\n")
    return tmp_path


def paths(files, *names):
    return [str(files / n) for n in names]


def test_records_infer_one_task_a_goal_predicate(files, capsys):
    d, p, a, b = paths(files, "d.pddl", "p.pddl", "direct.plan", "sas_plan")
    out = files / "sub" / "r.jsonl"
    assert main(["records", d, p, a, b, "--out", str(out)]) == 0
    assert "2 plan(s)" in capsys.readouterr().err
    r1, r2 = read_dataset(out)
    assert (r1.id, r2.id) == ("direct.plan", "sas_plan")
    assert r1.domain == "../d.pddl" and r1.tasks == ["AT"] and r2.plan == DETOUR
    assert r1.extra["task_goals"] == {"AT": "at"} and r1.source == "plan-file"
    assert sorted(r1.public_goal) == ["(at pkg1 c)", "(at robot1 b)"]


def test_public_goal_by_predicate_file_and_atom(files, capsys):
    d, p, a = paths(files, "d.pddl", "p.pddl", "direct.plan")
    (files / "public.txt").write_text("; what the human knows\n(at pkg1 c)\n")
    out = str(files / "r.jsonl")
    for flags in (["--public-goals", str(files / "public.txt")],
                  ["--public-goal", "(AT pkg1 c)"], ["--public-goal", "(at pkg* *)"]):
        assert main(["records", d, p, a, *flags, "--out", out]) == 0
        (rec,) = read_dataset(out)
        assert rec.public_goal == ["(at pkg1 c)"]
    assert main(["records", d, p, a, "--public-predicate", "at", "--out", out]) == 0
    assert len(read_dataset(out)[0].public_goal) == 2
    capsys.readouterr()


def test_patterns_name_the_parts_of_every_problem(files, capsys):
    d, p, p2, a, b, c = paths(files, "d.pddl", "p.pddl", "p2.pddl", "direct.plan",
                              "sas_plan", "p2.plan")
    out = str(files / "r.jsonl")
    assert main(["records", d, p, a, b, *PATTERNS, "--id-prefix", "p", "--out", out]) == 0
    assert main(["records", d, p2, c, *PATTERNS, "--id-prefix", "q", "--append",
                 "--out", out]) == 0
    assert "warning" not in capsys.readouterr().err
    recs = read_dataset(out)
    assert [r.id for r in recs] == ["p-000", "p-001", "q-000"]
    assert recs[2].extra["task_goals"] == {"DELIVER": ["(at pkg* *)"],
                                           "PARK": ["(at robot? *)"]}
    labelled = files / "l.jsonl"
    assert main(["label", "model", out, "--human-domain", d, "--out", str(labelled),
                 "--quiet"]) == 0
    keys = [[lp.key() for lp in r.labels] for r in read_dataset(labelled)]
    # distances (DELIVER, PARK) to (at pkg c), (at robot1 b): (4, 1) (3, 1) (2, 0) (1, 1)
    # (0, 1) (0, 0); next is the unfinished part nearer (none on a tie); the first move
    # serves both; the pattern resolves in the second problem too
    direct = ["START/PARK", "DELIVER/PARK", "DELIVER+PARK/DELIVER", "DELIVER/-",
              "DELIVER/PARK", "PARK/-"]
    assert keys[0] == direct and keys[2] == direct
    # the detour: away (distance 5 -> 6, no label), back (DELIVER 5 -> 4, PARK 0 -> 1)
    assert keys[1][:3] == ["START/PARK", "-/-", "DELIVER/PARK"]


def test_uncovered_public_atoms_are_warned(files, capsys):
    d, p, a = paths(files, "d.pddl", "p.pddl", "direct.plan")
    out = str(files / "r.jsonl")
    assert main(["records", d, p, a, "--task", "(at pkg* *)=DELIVER", "--out", out]) == 0
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "(at robot1 b)" in err and "--task" in err
    assert main(["label", "model", out, "--human-domain", d, "--out",
                 str(files / "l.jsonl"), "--quiet"]) == 0
    assert "no task names the public atom(s) (at robot1 b)" in capsys.readouterr().err


def test_bad_input_is_one_error_line(files, capsys):
    d, p, a = paths(files, "d.pddl", "p.pddl", "direct.plan")
    (files / "bad.plan").write_text("(move robot1 a c)\n")
    (files / "empty.txt").write_text("nothing here\n")
    out = str(files / "r.jsonl")
    cases = [
        (["--public-predicate", "carrying"], "no atom of the goal has it"),
        (["--public-goal", "(at pkg1 a)"], "not an atom of the problem's goal"),
        (["--public-goal", "(at box* *)"], "no atom of the problem's goal matches"),
        (["--public-goals", str(files / "empty.txt")], "no atom like"),
        (["--task", "(at x=y"], "expected"),
    ]
    for flags, text in cases:
        assert main(["records", d, p, a, *flags, "--out", out]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("error: ") and text in err, err
    assert main(["records", d, p, str(files / "bad.plan"), "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.plan" in err and "step 1" in err
    assert main(["records", d, p, a, "--out", out]) == 0
    assert main(["records", d, p, a, "--append", "--out", out]) == 2
    assert "is in the dataset already" in capsys.readouterr().err


def test_judge_plan_files_and_a_model(files, capsys):
    d, p, a, b = paths(files, "d.pddl", "p.pddl", "direct.plan", "sas_plan")
    assert main(["judge", d, p, a, b, *PATTERNS, "--json"]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [r["theta"] for r in rows[:2]] == [1.0, pytest.approx(6 / 7)]
    assert [r["length"] for r in rows[:2]] == [5, 7] and rows[1]["cost"] == 7
    assert rows[2]["summary"]["best_by_judge"] == ["direct.plan"]
    # a model trained on the labelled plans: θ̂ beside θ, equal to score's
    data, labelled = str(files / "r.jsonl"), str(files / "l.jsonl")
    assert main(["records", d, p, a, b, *PATTERNS, "--out", data]) == 0
    assert main(["label", "model", data, "--human-domain", d, "--out", labelled,
                 "--quiet"]) == 0
    model = str(files / "m.model")
    assert main(["train", labelled, "--out", model, "--no-cv", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["score", model, labelled, "--json", "--quiet"]) == 0
    scored = [json.loads(x) for x in capsys.readouterr().out.splitlines() if "id" in x]
    assert main(["judge", d, p, a, b, *PATTERNS, "--model", model, "--json"]) == 0
    rows = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert [r["theta_pred"] for r in rows[:2]] == [s["theta"] for s in scored]
    assert [r["theta"] for r in rows[:2]] == [s["theta_true"] for s in scored]
    summary = rows[2]["summary"]
    assert summary["theta_mae"] == pytest.approx(
        sum(abs(r["theta"] - r["theta_pred"]) for r in rows[:2]) / 2, abs=1e-6)
    assert 0 <= summary["label_accuracy"] <= 1
    # text: one row a plan and the summary line
    assert main(["judge", d, p, a, b, *PATTERNS, "--model", model]) == 0
    text = capsys.readouterr().out.splitlines()
    assert len(text) == 4 and text[-1].startswith("summary: 2 plan(s)")
    # a model of another vocabulary is refused in one line
    assert main(["judge", d, p, a, "--model", model]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "m.model" in err and "tasks" in err


def test_candidates_without_task_infer_the_vocabulary(files, capsys):
    d, p = paths(files, "d.pddl", "p.pddl")
    out = files / "c.jsonl"
    assert main(["candidates", d, p, "--k", "2", "--out", str(out)]) == 0
    capsys.readouterr()
    recs = read_dataset(out)
    assert recs[0].tasks == ["AT"] and recs[0].extra["task_goals"] == {"AT": "at"}


def test_render_draws_any_domains_plan_as_a_timeline(files, capsys):
    from explicable.domains.timeline import NONE_LANE, cells

    d, p, b = paths(files, "d.pddl", "p.pddl", "sas_plan")
    data, labelled = str(files / "r.jsonl"), str(files / "l.jsonl")
    assert main(["records", d, p, b, *PATTERNS, "--out", data]) == 0
    assert main(["label", "model", data, "--human-domain", d, "--out", labelled,
                 "--quiet"]) == 0
    (rec,) = read_dataset(labelled)
    marks = cells(rec)
    # the detour's first step: no task explains it; the second: DELIVER, next PARK
    assert [m for m in marks if m[0] == 1] == [(1, NONE_LANE, "none")]
    assert [m for m in marks if m[0] == 2] == [(2, "DELIVER", "current"), (2, "PARK", "next")]
    assert sum(kind == "none" for _, _, kind in marks) == 1
    svg = files / "t.svg"
    assert main(["render", labelled, "--out", str(svg)]) == 0
    text = svg.read_text()
    assert text.startswith("<?xml") and "(move robot1 a b)" in text
    png = files / "t.png"
    assert main(["render", labelled, "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()


def test_an_exact_distance_out_of_reach_names_its_state_and_falls_back_when_asked(files,
                                                                                  capsys):
    from explicable.datasets.labeller import ModelBasedLabeller, OutOfReach, TaskSpec

    tiny = dict(max_states=1, fd_time_limit=1e-4)
    specs = [TaskSpec.parse(t) for t in ("(at pkg* *)=DELIVER", "(at robot? *)=PARK")]
    exact = ModelBasedLabeller(DOMAIN, problem(), specs, **tiny)
    with pytest.raises(OutOfReach, match=r"the initial state s_0 to \(at robot1 b\) \(at pkg1 c\)") as got:
        exact.label(DETOUR)
    assert got.value.step == 0
    bounded = ModelBasedLabeller(DOMAIN, problem(), specs, human="bounded")
    falls = ModelBasedLabeller(DOMAIN, problem(), specs, fallback="bounded", **tiny)
    labels, info = falls.label_with_info(DETOUR)
    assert labels == bounded.label(DETOUR) and info["fallback"]["step"] == 0
    assert info["human"] == "bounded"
    # the command line: one error line naming the state, or the fallback with a warning
    d, p, b = paths(files, "d.pddl", "p.pddl", "sas_plan")
    data, out = str(files / "r.jsonl"), str(files / "l.jsonl")
    assert main(["records", d, p, b, *PATTERNS, "--out", data]) == 0
    capsys.readouterr()
    flags = ["--max-states", "1", "--fd-time-limit", "0.0001", "--quiet", "--out", out]
    assert main(["label", "model", data, "--human-domain", d, *flags]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no exact distance for the initial state s_0" in err \
        and "--fallback bounded" in err
    assert main(["label", "model", data, "--human-domain", d, *flags, "--fallback",
                 "bounded", "--json"]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("warning: ") and "labelled by the bounded human" in \
        captured.err
    assert json.loads(captured.out)["fallback"]["from"] == "exact"
    assert [lp.key() for lp in read_dataset(out)[0].labels] == [lp.key() for lp in labels]

"""The Python API (explicable.api, re-exported at the package top) on a small courier
domain: every step checked against hand-counted values or a second computation."""

from __future__ import annotations

import inspect
import random
from pathlib import Path

import pytest
from sphinx.pycode import ModuleAnalyzer

import explicable as ex
from explicable import api
from explicable.labels.pairs import pair
from explicable.synthesis.select import expd_select, group_by_problem

DOMAIN = Path(__file__).resolve().parents[1] / "docs" / "tutorial" / "courier.pddl"


def problem_text(start: int, pkg: int, dest: int, secret: int | None = None,
                 closed: tuple[tuple[int, int], ...] = ()) -> str:
    """A 3 x 3 courier problem (cells c0-c8, row by row); ``closed``: missing links."""
    adj = []
    for c in range(9):
        x, y = c % 3, c // 3
        for d in (c + 1 if x < 2 else None, c + 3 if y < 2 else None):
            if d is not None and (c, d) not in closed:
                adj += [f"(adj c{c} c{d})", f"(adj c{d} c{c})"]
    goal = [f"(pkg-at p1 c{dest})"] + ([f"(visited c{secret})"] if secret is not None else [])
    return (f"(define (problem courier-{start}-{pkg}-{dest}) (:domain courier)\n"
            f"  (:objects {' '.join(f'c{i}' for i in range(9))} - cell p1 - pkg)\n"
            f"  (:init (at c{start}) (pkg-at p1 c{pkg}) (free) {' '.join(adj)})\n"
            f"  (:goal (and {' '.join(goal)})))")


@pytest.fixture(scope="module")
def problem() -> api.Problem:
    return ex.load_problem(DOMAIN, problem_text(0, 2, 8))


@pytest.fixture(scope="module")
def records() -> list[ex.Record]:
    """FF's plans of 60 problems with a secret visit, labelled by the model-based human
    who knows only the delivery."""
    rng = random.Random(4)
    out = []
    for i in range(60):
        start, pkg, dest, secret = rng.sample(range(9), 4)
        q = ex.load_problem(DOMAIN, problem_text(start, pkg, dest, secret))
        out += ex.label(q, [ex.plan(q)], "DELIVER", public_goal=[f"(pkg-at p1 c{dest})"],
                        id_prefix=f"c{i}")
    return out


@pytest.fixture(scope="module")
def model(records) -> ex.LabelModel:
    return ex.LabelModel(seed=0).fit(records[:45])


def test_every_public_name_has_a_docstring_and_is_the_apis():
    assert ex.__all__ == api.__all__
    data_docs = ModuleAnalyzer.for_module("explicable.api").find_attr_docs()
    for name in ex.__all__:
        obj = getattr(ex, name)
        assert obj is getattr(api, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"{name} has no docstring"
            if inspect.isclass(obj):
                assert obj.__doc__ != object.__doc__, f"{name} has no docstring"
        else:   # a constant: its ``#:`` comment, which the reference shows
            assert "".join(data_docs.get(("", name), [])).strip(), f"{name} has no doc"
        if inspect.isfunction(obj):
            hints = inspect.get_annotations(obj)
            params = [p for p in inspect.signature(obj).parameters if p != "self"]
            assert set(params) <= set(hints) and "return" in hints, f"{name}: type hints"
    with pytest.raises(AttributeError):
        ex.not_a_name  # noqa: B018


def test_paths_and_texts_load_the_same_problem(problem, tmp_path):
    text = ex.load_problem(DOMAIN.read_text(), problem_text(0, 2, 8))
    (tmp_path / "p.pddl").write_text(problem_text(0, 2, 8))
    path = ex.load_problem(str(DOMAIN), tmp_path / "p.pddl")
    assert text.task.facts == problem.task.facts == path.task.facts
    assert problem.goal == ("(pkg-at p1 c8)",)
    assert problem.domain_file == str(DOMAIN)
    assert Path(text.domain_file).read_text() == DOMAIN.read_text()
    with pytest.raises(ex.InputError, match="domain file not found"):
        ex.load_problem(tmp_path / "missing.pddl", problem_text(0, 2, 8))
    with pytest.raises(ex.InputError, match="problem"):
        ex.load_problem(DOMAIN, "(define (problem x) (:domain courier) (:init (at c0)")
    with pytest.raises(ex.InputError, match=r"\(pkg-at p1 c99\) is not a fact"):
        problem.public_goal(["(pkg-at p1 c99)"])


def test_planners_give_valid_plans_of_the_right_cost(problem):
    assert {"ff", "ff-expd", "opt", "lama", "astar", "balanced"} <= set(ex.planners_available())
    # hand-counted: c0 -> c1 -> c2, pick, c2 -> c5 -> c8, drop: 6 actions
    for name in ("ff", "opt", "lama", "astar"):
        p = ex.plan(problem, name)
        v = ex.validate(problem, p)
        assert v.valid and v.cost == p.cost == len(p) == 6, name
        assert p.planner == name and p.theta_hat is None
    p = ex.plan(problem)
    assert list(p) == list(p.actions) and p[2] == "(pick p1 c2)"
    assert p.text().splitlines()[-1] == "; cost = 6 (unit cost)"
    bad = ex.validate(problem, ["(move c0 c1)", "(pick p1 c2)"])
    assert not bad.valid and bad.failed_step == 2
    with pytest.raises(ex.InputError, match="unknown planner 'nope'"):
        ex.plan(problem, "nope")
    with pytest.raises(ex.InputError, match="needs a model"):
        ex.plan(problem, "ff-expd")
    walled = ex.load_problem(DOMAIN, problem_text(0, 2, 8, closed=((7, 8), (5, 8))))
    with pytest.raises(ex.NoPlanError, match="unsolvable"):
        ex.plan(walled, "opt")


def test_kstar_candidates_are_the_cheapest_valid_plans(problem):
    plans = ex.candidates(problem, k=8)
    assert len(plans) == 8 and len({p.actions for p in plans}) == 8
    assert [p.cost for p in plans] == sorted(p.cost for p in plans)
    assert plans[0].cost == ex.plan(problem, "opt").cost == 6
    assert all(ex.validate(problem, p).valid for p in plans)
    assert [p.info["rank"] for p in plans] == list(range(8))


def test_settings_and_presets():
    e3 = ex.preset("e3")
    assert (e3.policies, e3.detours, e3.improve, e3.optimal) == (2, True, True, True)
    assert e3.weights["theta"] == 4.0 and not e3.beam and not e3.fallback_lookahead
    assert ex.PRESETS["default"] == ex.ExpdSettings()
    assert e3.with_(beam=True).beam and not e3.beam
    assert ex.ExpdSettings(weights="theta=2").weights["theta"] == 2.0
    with pytest.raises(ex.InputError, match="policies must be 1 or 2"):
        ex.ExpdSettings(policies=3)
    with pytest.raises(ex.InputError, match="unknown preset 'e9'"):
        ex.preset("e9")


def test_the_model_based_human_labels_by_hand_counted_distances(problem):
    direct = ["(move c0 c1)", "(move c1 c2)", "(pick p1 c2)", "(move c2 c5)",
              "(move c5 c8)", "(drop p1 c8)"]
    [rec] = ex.label(problem, [direct], "DELIVER")
    assert rec.labels == [pair("START", "DELIVER")] + [pair("DELIVER", "DELIVER")] * 5 \
        + [pair("DELIVER", ())]
    assert ex.theta(rec.labels) == 1.0
    # a detour c0 -> c3 -> c0 first: the distance goes 6 -> 7 -> 6, so only the first
    # step is inexplicable (the way back shortens the distance again)
    [detour] = ex.label(problem, [["(move c0 c3)", "(move c3 c0)", *direct]], "DELIVER")
    assert detour.labels[1:3] == [pair((), ()), pair("DELIVER", "DELIVER")]
    assert ex.theta(detour.labels) == pytest.approx(7 / 8)
    human = ex.model_human(problem, "DELIVER")
    assert human.label(direct) == rec.labels
    assert ex.label(problem, [direct], human=human)[0].labels == rec.labels


def test_fit_predict_score_select_on_records(records, model):
    test = records[45:]
    batch = model.predict(test)
    assert batch == [model.predict_one(r) for r in test]
    hits = sum(p == t for r, pr in zip(test, batch, strict=True)
               for p, t in zip(pr, r.labels, strict=True))
    assert model.score(test) == hits / sum(len(r.labels) for r in test)
    assert model.score(test) > 0.9
    # select among K* plans: the plan of highest predicted theta, as expd_select on records
    q = ex.load_problem(DOMAIN, problem_text(0, 2, 8, secret=6))
    plans = ex.candidates(q, k=12, model=model, public_goal=["(pkg-at p1 c8)"])
    choice = ex.select(model, plans)
    assert choice.value == max(p.theta_hat for p in plans)
    assert choice.index == [p.theta_hat for p in plans].index(choice.value)
    recs = [p.to_record(model.tasks_, id=f"k{i}") for i, p in enumerate(plans)]
    assert expd_select(model, recs).index == choice.index
    group = group_by_problem(recs)[0]
    assert ex.select(model, group).index == choice.index


def test_ff_expd_with_e3s_setting_gives_valid_plans_with_their_measures(model, tmp_path):
    q = ex.load_problem(DOMAIN, problem_text(0, 2, 8, secret=6))
    public = ["(pkg-at p1 c8)"]
    ff = ex.plan(q, model=model, public_goal=public)
    for settings in ("single", "e3", ex.ExpdSettings(weights={"theta": 4.0}, policies=2)):
        p = ex.plan(q, "ff-expd", model=model, settings=settings, public_goal=public)
        v = ex.validate(q, p)
        assert v.valid and v.cost == p.cost
        assert "(visited c6)" in q.task.atoms(v.states[-1])   # the secret visit is made
        rec = p.to_record(model.tasks_)
        assert (p.theta_hat, p.beta_hat) == model.predict_measures(rec)
        assert p.public_goal == tuple(public) and p.info["policies"] in (1, 2)
    assert p.theta_hat >= ff.theta_hat
    model.save(tmp_path / "m.json")
    again = ex.plan(q, "ff-expd", model=tmp_path / "m.json", settings="single",
                    public_goal=public)
    assert again.actions == ex.plan(q, "ff-expd", model=model, settings="single",
                                    public_goal=public).actions
    assert ex.load_model(tmp_path / "m.json").tasks_ == ("DELIVER",)


def test_explain_names_the_fact_the_human_does_not_know(problem):
    opt = ex.plan(problem, "opt")
    # the human believes c1 and c2 are not linked, so the plan through them looks wrong
    human = problem_text(0, 2, 8, closed=((1, 2),))
    x = ex.explain_plan(problem, opt, DOMAIN, human_problem=human, per_action=False)
    assert [e.text() for e in x.edits] == ["(adj c1 c2) holds initially"]
    assert (x.plan_cost, x.human_optimal_cost) == (6, 8)   # around: c0 c3 c4 c5 c2 ...
    assert x.verified.complete and x.verified.optimal_cost == 6


def test_records_round_trip_through_a_dataset_file(records, tmp_path):
    ex.write_records(tmp_path / "d.jsonl", records[:5])
    back = ex.read_records(tmp_path / "d.jsonl")
    assert [r.to_json() for r in back] == [r.to_json() for r in records[:5]]


def test_built_in_datasets_and_other_observers():
    rover = ex.generate("rover", 6, seed=1)
    assert [r.to_json() for r in rover] == [r.to_json() for r in ex.generate("rover", 6, seed=1)]
    assert all(len(r.labels) == len(r.plan) + 1 for r in rover)
    # the spec's observer is the generator's simulated human: the same labels again
    again = ex.relabel(rover, "spec")
    assert [r.labels for r in again] == [r.labels for r in rover]
    assert [r.extra["plan_id"] for r in again] == [r.id for r in rover]
    three = ex.relabel(rover[:2], "boltzmann", annotators=3, seed=2)
    assert len(three) == 6 and three == ex.relabel(rover[:2], "boltzmann", annotators=3, seed=2)
    household = ex.generate("household", 3, seed=0)
    assert len(household) == 3 and all(r.domain == "household" for r in household)
    with pytest.raises(ex.InputError, match="unknown dataset domain 'mars'"):
        ex.generate("mars")
    with pytest.raises(ex.InputError):
        ex.relabel(rover, "telepathic")


def test_bad_arguments_are_the_projects_errors(problem):
    cases = [
        (lambda: ex.plan(problem, time_limit="10"), "time_limit must be a positive number"),
        (lambda: ex.plan(problem, time_limit=float("nan")), "time_limit must be"),
        (lambda: ex.plan(problem, node_limit=1.5), "node_limit must be a positive whole"),
        (lambda: ex.plan(problem, public_goal=5), "a public goal is a sequence of atoms"),
        (lambda: ex.plan(problem, "ff-expd", model=5), "model must be a LabelModel"),
        (lambda: ex.plan(problem, "ff-expd", model="missing.json"), "model file not found"),
        (lambda: ex.plan("domain.pddl"), "plan takes a Problem"),
        (lambda: ex.load_problem(5, "(define)"), "the domain must be a path or a PDDL text"),
        (lambda: ex.validate(problem, "(move c0 c1)"), "a plan is a sequence of action"),
        (lambda: ex.label(problem, [["(move c0 c1)"]]), "label needs tasks"),
        (lambda: ex.label(problem, [["(fly c0)"]], "DELIVER"), "unknown action 'fly'"),
        (lambda: ex.label(problem, [[]], "DELIVER", human="psychic"), "unknown human"),
        (lambda: ex.select(ex.LabelModel(), []), "no candidate plans"),
        (lambda: ex.select(ex.LabelModel(), [ex.plan(problem)]), "not fitted yet"),
    ]
    for call, message in cases:
        with pytest.raises(ex.InputError, match=message):
            call()
    assert ex.plan(problem, public_goal=iter(["(pkg-at p1 c8)"])).public_goal \
        == ("(pkg-at p1 c8)",)

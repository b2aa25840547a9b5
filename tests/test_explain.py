"""Explanations by model reconciliation: hand-made model pairs with a known minimal
explanation, the blocks world's and the rover's, bad inputs."""

from __future__ import annotations

import json
import random

import pytest

from explicable.cli import main
from explicable.errors import InputError, NoPlanError
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer
from explicable.search import fast_downward

DOMAIN = """(define (domain routes)
  (:requirements :strips :typing :negative-preconditions :action-costs)
  (:types place door)
  (:predicates (at ?p - place) (link ?a ?b - place ?d - door) (locked ?d - door)
               (visited ?p - place) (painted ?p - place) (broken ?p - place))
  (:functions (total-cost) - number (toll ?d - door) - number)
  (:action walk
    :parameters (?a ?b - place ?d - door)
    :precondition (and (at ?a) (link ?a ?b ?d) (not (locked ?d)))
    :effect (and (not (at ?a)) (at ?b) (visited ?b) (increase (total-cost) (toll ?d))))
  (:action jump
    :parameters (?a ?b - place)
    :precondition (and (at ?a) JUMP_PRE)
    :effect (and (not (at ?a)) (at ?b) (visited ?b) (increase (total-cost) JUMP_COST))))
"""

PROBLEM = """(define (problem trip) (:domain routes)
  (:objects s m x t - place d1 d2 d3 d4 - door)
  (:init (at s) (link s t d1) (link s t d2) (link s m d3) (link m t d4) (link s x d3)
         (link x t d4) INIT
         (= (toll d1) 3) (= (toll d2) 3) (= (toll d3) 1) (= (toll d4) 1) (= (total-cost) 0))
  (:goal (and GOAL))
  (:metric minimize (total-cost)))
"""


def domain(jump_pre: str = "(painted ?b)", jump_cost: str = "5") -> str:
    return DOMAIN.replace("JUMP_PRE", jump_pre).replace("JUMP_COST", jump_cost)


def problem(init: str = "", goal: str = "(at t)", tolls: dict[str, int] | None = None) -> str:
    text = PROBLEM.replace("INIT", init).replace("GOAL", goal)
    for door, value in (tolls or {}).items():
        text = text.replace(f"(= (toll {door}) 3)", f"(= (toll {door}) {value})")
    return text


VIA_M = ["(walk s m d3)", "(walk m t d4)"]
VIA_X = ["(walk s x d3)", "(walk x t d4)"]


def explain(agent_domain: str, agent_problem: str, human_domain: str, plan: list[str],
            human_problem: str | None = None, public_goal: list[str] | None = None,
            kind: str = "mce"):
    models = ModelPair(agent_domain, agent_problem, human_domain, human_problem, public_goal)
    return models, Explainer(models, plan).explain(kind)


def texts(edits) -> list[str]:
    return [e.text() for e in edits]


def test_one_cost_difference():
    _, x = explain(domain(jump_pre="", jump_cost="5"), problem(),
                   domain(jump_pre="", jump_cost="1"), VIA_M)
    assert texts(x.differences) == ["(jump ?a ?b) costs 5, not 1"]
    assert texts(x.edits) == ["(jump ?a ?b) costs 5, not 1"]
    assert x.plan_cost == 2 and x.human_optimal_cost == 1
    assert x.verified.complete and x.verified.optimal_cost == 2


def test_one_precondition_difference():
    _, x = explain(domain(jump_pre="(painted ?b)", jump_cost="1"), problem(),
                   domain(jump_pre="", jump_cost="1"), VIA_M)
    assert texts(x.edits) == ["(jump ?a ?b) requires (painted ?b)"]
    assert x.human_optimal_cost == 1 and x.verified.optimal_cost == 2


def test_one_hidden_goal():
    _, x = explain(domain(), problem(goal="(at t) (visited x)", tolls={"d1": 1}), domain(), VIA_X,
                   public_goal=["(at t)"])
    assert texts(x.differences) == ["the goal includes (visited x)"]
    assert texts(x.edits) == ["the goal includes (visited x)"]
    # the detour's first step is what the human cannot explain, until told the goal
    assert [(a["step"], texts_of(a["edits"])) for a in x.actions] == \
        [(1, ["the goal includes (visited x)"])]


def test_one_effect_the_human_does_not_know():
    # the human thinks walking marks nothing visited: the goal looks unreachable to them
    human = domain().replace("(at ?b) (visited ?b) (increase (total-cost) (toll ?d))",
                             "(at ?b) (increase (total-cost) (toll ?d))")
    goal = "(at t) (visited x)"
    _, x = explain(domain(), problem(goal=goal), human, VIA_X, human_problem=problem(goal=goal))
    assert texts(x.differences) == ["(walk ?a ?b ?d) makes (visited ?b) true"]
    assert texts(x.edits) == texts(x.differences)
    assert x.human_optimal_cost is None and x.verified.optimal_cost == 2


def texts_of(edits: list[dict] | None) -> list[str] | None:
    return None if edits is None else [e["text"] for e in edits]


def test_two_independent_facts_and_an_irrelevant_one():
    tolls = {"d1": 1, "d2": 1}
    agent = problem(init="(locked d1) (locked d2) (broken x)", tolls=tolls)
    _, x = explain(domain(), agent, domain(), VIA_M, human_problem=problem(tolls=tolls))
    assert texts(x.differences) == ["(broken x) holds initially", "(locked d1) holds initially",
                                    "(locked d2) holds initially"]
    assert len(x.relevant) == 2       # (broken x) touches nothing relevant: pruned
    assert texts(x.edits) == ["(locked d1) holds initially", "(locked d2) holds initially"]
    for kind in ("minimal", "mme"):
        _, y = explain(domain(), agent, domain(), VIA_M, human_problem=problem(tolls=tolls),
                       kind=kind)
        assert texts(y.edits) == texts(x.edits)


def test_cost_function_values_are_the_edits():
    # the agent's walk costs (toll ?d); the human thinks every step costs 1
    human = DOMAIN.replace("(increase (total-cost) (toll ?d))", "(increase (total-cost) 1)")
    human = human.replace("JUMP_PRE", "(painted ?b)").replace("JUMP_COST", "5")
    _, x = explain(domain(), problem(tolls={"d1": 3, "d2": 4}), human, VIA_M)
    assert texts(x.differences) == ["(toll d1) is 3, not 1", "(toll d2) is 4, not 1"]
    assert texts(x.edits) == ["(toll d1) is 3, not 1", "(toll d2) is 4, not 1"]


def test_already_optimal_plan_needs_no_edit():
    _, x = explain(domain(), problem(), domain(jump_cost="7"), VIA_M)
    assert x.edits == () and x.actions == []


def test_mce_is_smallest_and_checked_against_fast_downward():
    # the blocks world: E6's OPT plans are explained by the heavy blocks' lift costs
    from explicable.datasets.blocks import test_problems
    from explicable.domains.blocks.scenario import domain_text, human_domain_text

    prob = test_problems(0)[4]
    opt = fast_downward.solve(domain_text(), prob.problem)
    models = ModelPair(domain_text(), prob.problem, human_domain_text())
    ex = Explainer(models, opt.plan)
    x = ex.explain()
    assert texts(x.edits) == ["(lift-cost b3) is 5, not 1"]
    assert all(e.kind == "cost-value" and e.agent == "5" and e.human == "1"
               for e in x.differences)
    assert {e.item for e in x.differences} == {f"(lift-cost {b})"
                                              for b in sorted(prob.scenario.heavy)}
    # no smaller set is complete, and the human's own model expects a cheaper plan
    assert not ex.check(()).complete and x.human_optimal_cost < x.plan_cost
    assert x.verified.optimal_cost == opt.cost


@pytest.mark.slow
def test_rover_optimal_plan_is_explained_by_the_hidden_goals_it_serves():
    from explicable.domains import domain_path
    from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal
    from explicable.domains.rover.solver import random_optimal_plans
    from explicable.model.ground import read_text

    scn = generate_scenario(random.Random(5), max_hidden=2, min_hidden=2)
    dom = read_text(domain_path("rover", None), "domain")
    plan = random_optimal_plans(scn, 1, random.Random(0))[0]
    models = ModelPair(dom, problem_pddl(scn), dom, None, public_goal(scn))
    x = Explainer(models, plan, search="astar(ipdb(max_time=1))").explain(per_action=False)
    hidden = {f"(visited {scn.name(c)})" for c in scn.hidden}
    assert {e.item for e in x.differences} == hidden
    assert all(e.kind == "goal" for e in x.edits) and {e.item for e in x.edits} <= hidden
    assert x.verified.complete


# -- the command line --------------------------------------------------------------------------
@pytest.fixture
def files(tmp_path):
    (tmp_path / "d.pddl").write_text(domain(jump_pre="", jump_cost="5"))
    (tmp_path / "h.pddl").write_text(domain(jump_pre="", jump_cost="1"))
    (tmp_path / "p.pddl").write_text(problem())
    (tmp_path / "plan").write_text("\n".join(VIA_M) + "\n")
    return tmp_path


def test_cli_text_and_json(files, capsys):
    d, h, p, plan = (str(files / n) for n in ("d.pddl", "h.pddl", "p.pddl", "plan"))
    assert main(["explain", d, p, plan, "--human-domain", h]) == 0
    out = capsys.readouterr().out
    assert "(jump ?a ?b) costs 5, not 1" in out and "verified" in out
    assert main(["explain", d, p, plan, "--human-domain", h, "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["size"] == 1 and obj["verified"] == {"complete": True, "plan_cost": 2,
                                                    "optimal_cost": 2}
    assert obj["actions"][0]["step"] == 1


def test_cli_bad_inputs(files, capsys):
    d, h, p, plan = (str(files / n) for n in ("d.pddl", "h.pddl", "p.pddl", "plan"))
    other = files / "other.pddl"
    other.write_text(domain().replace("(broken ?p - place)", "(broken ?p - place) (wet)"))
    assert main(["explain", d, p, plan, "--human-domain", str(other)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "predicates" in err
    typed = files / "typed.pddl"
    typed.write_text(domain().replace("(:types place door)", "(:types place door gate)"))
    assert main(["explain", d, p, plan, "--human-domain", str(typed)]) == 2
    assert "types" in capsys.readouterr().err
    bad = files / "bad.plan"
    bad.write_text("(walk s t d3)\n")
    assert main(["explain", d, p, str(bad), "--human-domain", h]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not valid in the agent's model" in err
    assert main(["explain", d, p, plan, "--human-domain", h, "--public-goal", "(at q)"]) == 2
    capsys.readouterr()
    # a search Fast Downward cannot read (a traceback: it was taken for a time limit)
    assert main(["explain", d, p, plan, "--human-domain", h, "--search", "astar(((("]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: Fast Downward failed (exit code")
    assert "check --search" in err
    for limit in ("nan", "inf"):
        assert main(["explain", d, p, plan, "--human-domain", h, "--time-limit", limit]) == 2
        assert "--time-limit must be a positive number" in capsys.readouterr().err


def test_cli_suboptimal_plan_and_time_limit(files, capsys):
    d, h, p = (str(files / n) for n in ("d.pddl", "h.pddl", "p.pddl"))
    long = files / "long.plan"
    long.write_text("(walk s t d1)\n")      # cost 3, the agent's optimum is 2
    assert main(["explain", d, p, str(long), "--human-domain", h]) == 1
    err = capsys.readouterr().err
    assert "not optimal in the agent's model (cost 3, optimal 2)" in err
    assert "--planner opt" in err and err.count("\n") == 1
    with pytest.raises(NoPlanError, match="time limit"):
        models = ModelPair(domain(jump_pre="", jump_cost="5"), problem(),
                           domain(jump_pre="", jump_cost="1"))
        Explainer(models, VIA_M, time_limit=1e-9).explain()


def test_models_refuse_other_objects():
    with pytest.raises(InputError, match="objects"):
        ModelPair(domain(), problem(), domain(), problem().replace("d4 - door", "d4 d5 - door"))


# an atom that every action deleting it adds back (rovers' (available ?r), (channel_free
# ?l)): the translator proves it constant and leaves it out of the task's facts
RELAY = """(define (domain relay) (:requirements :strips)
  (:predicates (at ?p) (link ?a ?b) (ready) (visited ?p) (reported ?p))
  (:action walk :parameters (?a ?b)
    :precondition (and (at ?a) (link ?a ?b) (ready))
    :effect (and (not (at ?a)) (at ?b) (visited ?b)))
  (:action report :parameters (?p)
    :precondition (and (at ?p) (ready))
    :effect (and (not (ready)) (ready) (reported ?p))))
"""
RELAY_PROBLEM = """(define (problem r) (:domain relay) (:objects s x t)
  (:init (at s) (ready) (link s t) (link s x) (link x t))
  (:goal (and (reported t) (visited x))))
"""
RELAY_PLAN = ["(walk s x)", "(walk x t)", "(report t)"]


def test_constant_atoms_of_changed_predicates_are_static():
    from explicable.model.ground import ground_texts

    task = ground_texts(RELAY, RELAY_PROBLEM)
    assert task.fact("(ready)") is None and "(ready)" in task.static_atoms
    assert "(link s x)" in task.static_atoms and "(at s)" not in task.static_atoms
    # a state written with the static atoms keeps the plan's distances
    models = ModelPair(RELAY, RELAY_PROBLEM, RELAY, None, ["(reported t)"])
    _, text = models.render((), state=[*task.atoms(task.init), *task.static_atoms])
    assert "(ready)" in text and "(link s x)" in text


@pytest.mark.parametrize("astar_nodes", [20_000, 0])
def test_per_action_distances_from_fast_downward_keep_constant_atoms(monkeypatch,
                                                                     astar_nodes):
    # with no A* expansions every per-action distance comes from Fast Downward, on a state
    # written back as PDDL: (ready) must stay in it, or every distance is infinite and
    # every step "needs" an edit set that does not exist
    from explicable.explain import reconcile

    monkeypatch.setattr(reconcile, "ASTAR_NODES", astar_nodes)
    models = ModelPair(RELAY, RELAY_PROBLEM, RELAY, None, ["(reported t)"])
    x = Explainer(models, RELAY_PLAN).explain()
    assert texts(x.edits) == ["the goal includes (visited x)"]
    assert [(a["step"], texts_of(a["edits"])) for a in x.actions] == \
        [(1, ["the goal includes (visited x)"])]


def test_a_human_domain_with_its_own_cost_function():
    # the human thinks walking costs an effort per pair of places, not the door's toll
    human = domain(jump_pre="", jump_cost="5").replace(
        "(toll ?d - door) - number)", "(toll ?d - door) - number (effort ?a ?b - place))"
    ).replace("(increase (total-cost) (toll ?d))", "(increase (total-cost) (effort ?a ?b))")
    efforts = " ".join(f"(= (effort {a} {b}) {1 if (a, b) == ('s', 't') else 5})"
                       for a in "smxt" for b in "smxt")
    human_problem = problem().replace("(= (total-cost) 0)", f"(= (total-cost) 0) {efforts}")
    _, x = explain(domain(jump_pre="", jump_cost="5"), problem(), human, VIA_M,
                   human_problem=human_problem)
    assert texts(x.differences) == ["(walk ?a ?b ?d) costs (toll ?d), not (effort ?a ?b)"]
    assert texts(x.edits) == texts(x.differences)
    assert x.human_optimal_cost == 1 and x.verified.optimal_cost == 2
    with pytest.raises(InputError, match="no values"):   # the human problem gives them
        ModelPair(domain(jump_pre="", jump_cost="5"), problem(), human)
    other = human.replace("(effort ?a ?b - place))", "(effort ?a - place ?d - door))") \
        .replace("(toll ?d - door) - number", "(toll ?d - place) - number")
    with pytest.raises(InputError, match="function toll with other arguments"):
        ModelPair(domain(jump_pre="", jump_cost="5"), problem(), other, human_problem)


def test_an_action_the_time_limit_stopped_is_not_called_unexplainable():
    from explicable.commands.explain import format_explanation

    models = ModelPair(RELAY, RELAY_PROBLEM, RELAY, None, ["(reported t)"])
    x = Explainer(models, RELAY_PLAN).explain(per_action=False)
    x.actions = [{"step": 1, "action": RELAY_PLAN[0], "edits": None, "stopped": True}]
    x.actions_done = False
    text = format_explanation(x)
    assert "step 1 (walk s x): (not finished: the time limit)" in text
    assert "no set of edits" not in text

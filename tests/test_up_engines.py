"""The unified-planning engines (explicable.up): UP's own example problems and PDDL files
read by UP's reader, solved through UP's factory by name, every plan checked by UP's own
validator; statuses (unsolvable only when proved, time limits), K*'s top-k against UP's
Fast Downward engine, and the validator's verdicts against UP's."""

from __future__ import annotations

import random
import re
import warnings
from pathlib import Path

import pytest
import unified_planning.model as up_model
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.plans import SequentialPlan
from unified_planning.shortcuts import (
    AnytimePlanner,
    BoolType,
    Fluent,
    InstantaneousAction,
    Object,
    OneshotPlanner,
    PlanValidator,
    Problem,
    UserType,
    get_environment,
)
from unified_planning.test.examples import get_example_problems

import explicable as ex
import explicable.up
from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate
from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal
from explicable.features import tail_augmenter
from explicable.heuristics.relaxed import Relaxation
from explicable.up.bridge import KSTAR_KIND, PLANNER_KIND, Written
from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem

get_environment().credits_stream = None  # UP prints each engine's credits otherwise
NAMES = explicable.up.register()
EXAMPLES = get_example_problems()

#: UP's example problems within the toolkit's kinds (classical: STRIPS, typing, negative,
#: disjunctive, quantified conditions, conditional effects, action costs); the other UP
#: examples are numeric, temporal, hierarchical (HTN), scheduling or multi-agent
CLASSICAL = ["basic", "basic_conditional", "complex_conditional",
             "basic_without_negative_preconditions", "basic_nested_conjunctions", "basic_exists",
             "basic_forall", "basic_with_costs", "basic_with_object_constant",
             "robot_no_negative_preconditions", "robot_loader", "robot_loader_mod",
             "robot_loader_adv", "charge_discharge", "hierarchical_blocks_world", "safe_road",
             "robot_locations_connected_without_battery", "hierarchical_blocks_world_exists",
             "hierarchical_blocks_world_object_as_root", "hierarchical_blocks_world_with_object"]
#: refused, and the feature the refusal names
REFUSED = {"basic_numeric": "NUMERIC", "counter": "NUMERIC", "robot": "NUMERIC",
           "matchcellar": "CONTINUOUS_TIME", "basic_tils": "CONTINUOUS_TIME",
           "basic_oversubscription": "OVERSUBSCRIPTION", "htn-go": "HIERARCHICAL",
           "sched:basic": "SchedulingProblem", "basic_bool_fluent_param": "BOOL_FLUENT_PARAMETERS"}

#: relaxed-solvable but not solvable: the resource lies at the end of a one-way street
ONE_WAY = """(define (problem one-way) (:domain rover) (:objects l0 l1 l2 - cell)
  (:init (at l0) (adj l0 l1) (adj l0 l2) (adj l2 l0) (resource-at l1) (storage-empty l2))
  (:goal (stored l2)))"""
#: proved unsolvable by the translator: one resource, two storages to fill
TWO_STORES = """(define (problem two-stores) (:domain rover) (:objects l0 l1 l2 - cell)
  (:init (at l0) (adj l0 l1) (adj l1 l0) (adj l0 l2) (adj l2 l0) (resource-at l1)
         (storage-empty l0) (storage-empty l2))
  (:goal (and (stored l0) (stored l2))))"""


def read(domain: str, problem: str) -> up_model.Problem:
    return PDDLReader().parse_problem_string(domain, problem)


def up_valid(problem: up_model.Problem, plan: SequentialPlan) -> bool:
    """UP's own verdict (its SequentialPlanValidator)."""
    with PlanValidator(name="sequential_plan_validator") as v:
        return v.validate(problem, plan).status == ValidationResultStatus.VALID


def up_cost(problem: up_model.Problem, plan: SequentialPlan) -> int:
    """The plan's cost by UP's validator (its length without a cost metric)."""
    with PlanValidator(name="sequential_plan_validator") as v:
        res = v.validate(problem, plan)
    assert res.status == ValidationResultStatus.VALID
    return int(next(iter(res.metric_evaluations.values()))) if res.metric_evaluations \
        else len(plan.actions)


def fd_optimum(problem: up_model.Problem) -> int:
    """The optimal cost by UP's own Fast Downward engine (A* with LM-cut)."""
    with OneshotPlanner(name="fast-downward-opt") as planner, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # UP's engine does not know real-valued costs
        res = planner.solve(problem)
    # UP's engine says SOLVED_OPTIMALLY only for a problem with a cost metric
    assert res.status == (Status.SOLVED_OPTIMALLY if problem.quality_metrics
                          else Status.SOLVED_SATISFICING)
    return up_cost(problem, res.plan)


def solve(name: str, problem: up_model.Problem, timeout: float | None = None, **params):
    with OneshotPlanner(name=name, params=params) as planner:
        return planner.solve(problem, timeout=timeout)


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> Path:
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(60, max_hidden=3, seed=21), augment=tail_augmenter(copies=1))
    path = tmp_path_factory.mktemp("up-model") / "rover.model"
    m.save(path)
    return path


def test_register_lists_the_engines_once() -> None:
    factory = get_environment().factory
    assert NAMES == ["explicable-ff", "explicable-ff-expd", "explicable-kstar",
                     "explicable-validator"]
    assert set(NAMES) <= set(factory.engines)
    before = list(factory.engines)
    assert explicable.up.register() == NAMES
    assert list(factory.engines) == before
    # FF may be chosen by problem kind; the engines that need parameters by name only
    assert "explicable-ff" in factory.preference_list
    assert not {"explicable-ff-expd", "explicable-kstar"} & set(factory.preference_list)
    assert factory.engine("explicable-ff").supports(EXAMPLES["robot_loader"].problem.kind)
    assert not factory.engine("explicable-ff").supports(EXAMPLES["robot"].problem.kind)
    assert KSTAR_KIND <= PLANNER_KIND and not PLANNER_KIND <= KSTAR_KIND


@pytest.mark.parametrize("name", CLASSICAL)
def test_ff_solves_ups_classical_examples(name: str) -> None:
    case = EXAMPLES[name]
    assert case.problem.kind <= PLANNER_KIND
    res = solve("explicable-ff", case.problem)
    assert res.status == Status.SOLVED_SATISFICING, res.log_messages
    assert res.engine_name == "explicable-ff"
    assert isinstance(res.plan, SequentialPlan)
    # the plan's actions and objects are the user's own
    for a in res.plan.actions:
        assert a.action in case.problem.actions
        assert all(p.object() in case.problem.all_objects for p in a.actual_parameters)
    assert up_valid(case.problem, res.plan)
    assert int(res.metrics["cost"]) == up_cost(case.problem, res.plan)


@pytest.mark.parametrize("name", CLASSICAL)
def test_ff_expd_refuses_a_model_of_another_domain(name: str, model_file: Path) -> None:
    problem = EXAMPLES[name].problem
    res = solve("explicable-ff-expd", problem, model=str(model_file))
    if {a.name for a in problem.actions} & {"navigate", "observe", "load", "unload"}:
        # the robot loaders' load and unload are actions the rover model knows
        assert res.status == Status.SOLVED_SATISFICING and up_valid(problem, res.plan)
    else:
        assert res.status == Status.UNSUPPORTED_PROBLEM and res.plan is None
        assert "trained on another domain" in res.log_messages[0].message


@pytest.mark.parametrize("name", ["hierarchical_blocks_world", "robot_loader_adv"])
def test_ff_expd_with_a_model_of_a_up_example(name: str) -> None:
    """A model of the example's own domain (K*'s plans labelled by the model-based human,
    all through the Python API): FF-EXPD plans through UP as through the API."""
    problem = EXAMPLES[name].problem
    own = Written.of(problem).toolkit
    records = ex.label(own, ex.candidates(own, k=20), tasks="GOAL")
    model = ex.LabelModel(cv=False, seed=0).fit(records)
    res = solve("explicable-ff-expd", problem, timeout=60, model=model)
    assert res.status == Status.SOLVED_SATISFICING, res.log_messages
    assert up_valid(problem, res.plan)
    direct = ex.plan(own, "ff-expd", model=model)
    assert Written.of(problem).action_names(res.plan) == list(direct.actions)
    assert float(res.metrics["theta_hat"]) == pytest.approx(direct.theta_hat, abs=1e-6)


def test_ups_parallel_engine_runs_ours_in_other_processes() -> None:
    # UP's Parallel engine rebuilds the factory in each process from the registered
    # module and class names
    problem = EXAMPLES["robot_loader_adv"].problem
    with OneshotPlanner(names=["explicable-ff", "explicable-ff"],
                        params=[{}, {"node_limit": 10_000}]) as planner:
        res = planner.solve(problem)
    assert res.status == Status.SOLVED_SATISFICING
    assert up_valid(problem, res.plan)


@pytest.mark.parametrize("name", CLASSICAL)
def test_the_validator_agrees_with_ups(name: str) -> None:
    case = EXAMPLES[name]
    plan = case.valid_plans[0]
    with PlanValidator(name="explicable-validator") as ours:
        good = ours.validate(case.problem, plan)
        assert good.status == ValidationResultStatus.VALID, good.log_messages
        if good.metric_evaluations:
            assert list(good.metric_evaluations.values()) == [up_cost(case.problem, plan)]
        if not plan.actions:
            return
        # without its last action the plan misses the goal (UP's examples are minimal)
        short = SequentialPlan(plan.actions[:-1])
        with PlanValidator(name="sequential_plan_validator") as theirs:
            expected = theirs.validate(case.problem, short)
        got = ours.validate(case.problem, short)
        assert got.status == expected.status
        if got.status == ValidationResultStatus.INVALID:
            assert got.reason == expected.reason


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in CLASSICAL if EXAMPLES[n].problem.kind <= KSTAR_KIND])
def test_kstar_on_ups_examples(name: str) -> None:
    problem = EXAMPLES[name].problem
    with AnytimePlanner(name="explicable-kstar", params={"k": 2}) as kstar:
        results = list(kstar.get_solutions(problem, timeout=60))
    if name == "hierarchical_blocks_world_exists":
        # an existential goal: Fast Downward's translator makes it an axiom, which K*'s
        # LM-cut does not take
        assert [r.status for r in results] == [Status.UNSUPPORTED_PROBLEM]
        assert "unsupported feature" in results[0].log_messages[0].message
        return
    costs = [int(r.metrics["cost"]) for r in results]
    assert costs[0] == fd_optimum(problem) and costs == sorted(costs)
    assert [up_cost(problem, r.plan) for r in results] == costs
    assert results[-1].status in (Status.SOLVED_OPTIMALLY, Status.SOLVED_SATISFICING)


def test_the_validator_names_the_inapplicable_step() -> None:
    problem = read(ROVER_DOMAIN, rover_problem(2))
    plan = solve("explicable-ff", problem).plan
    nav = [a for a in plan.actions if a.action.name == "navigate"]
    # a navigation that skips the first step: its precondition (at ?from) does not hold
    broken = SequentialPlan(plan.actions[1:])
    with PlanValidator(name="explicable-validator") as v:
        res = v.validate(problem, broken)
    assert res.status == ValidationResultStatus.INVALID
    assert res.reason.name == "INAPPLICABLE_ACTION"
    assert res.inapplicable_action is broken.actions[0]
    assert "precondition (at " in res.log_messages[0].message
    assert nav  # the rover moves at all


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_what_the_toolkit_refuses_is_named(name: str) -> None:
    problem = EXAMPLES[name].problem
    engine = get_environment().factory.engine("explicable-ff")
    if isinstance(problem, up_model.Problem):
        assert not engine.supports(problem.kind)
    with OneshotPlanner(name="explicable-ff") as planner:
        planner.skip_checks = True  # past UP's own check of the kind: the engine's answer
        res = planner.solve(problem)
    assert res.status == Status.UNSUPPORTED_PROBLEM
    assert res.plan is None
    assert REFUSED[name] in res.log_messages[0].message


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_ff_on_rover_pddl_read_by_up(seed: int) -> None:
    text = rover_problem(seed, hidden=3)
    problem = read(ROVER_DOMAIN, text)
    res = solve("explicable-ff", problem)
    assert res.status == Status.SOLVED_SATISFICING
    assert up_valid(problem, res.plan)
    # the same plan as the toolkit's own FF (its Python API) on the PDDL texts
    own = ex.plan(ex.load_problem(ROVER_DOMAIN, text), "ff")
    assert Written.of(problem).action_names(res.plan) == list(own.actions)
    assert int(res.metrics["cost"]) == own.cost == len(own.actions)


def test_action_costs_from_pddl() -> None:
    # the heavy block h is lifted only when the goal needs it: cost counts lift-cost
    for goal, optimum in (("(on l2 l1)", 4), ("(on h l2)", 8)):
        problem = read(COSTS_DOMAIN, costs_problem(goal))
        assert fd_optimum(problem) == optimum
        res = solve("explicable-ff", problem)
        assert res.status == Status.SOLVED_SATISFICING
        assert up_valid(problem, res.plan)
        assert int(res.metrics["cost"]) == up_cost(problem, res.plan) >= optimum


def test_a_fractional_cost_is_refused_by_name() -> None:
    text = costs_problem("(on h l2)").replace("(lift-cost h) 5", "(lift-cost h) 5.5")
    res = solve("explicable-ff", read(COSTS_DOMAIN, text))
    assert res.status == Status.UNSUPPORTED_PROBLEM
    assert "Fractional numbers are not supported" in res.log_messages[0].message


def test_names_map_back_to_the_users_objects() -> None:
    """A problem built in UP with names PDDL does not allow as they are (upper case, a
    keyword, a dash-less clash): the plan holds the user's own objects."""
    Room = UserType("Room")
    at = Fluent("At", BoolType(), r=Room)
    move = InstantaneousAction("Move", frm=Room, to=Room)
    frm, to = move.parameters
    move.add_precondition(at(frm))
    move.add_effect(at(frm), False)
    move.add_effect(at(to), True)
    problem = Problem("Rooms With Spaces")
    problem.add_fluent(at, default_initial_value=False)
    problem.add_action(move)
    rooms = [Object(n, Room) for n in ("Kitchen", "and", "Hall-1", "x")]
    problem.add_objects(rooms)
    problem.set_initial_value(at(rooms[0]), True)
    problem.add_goal(at(rooms[2]))
    res = solve("explicable-ff", problem)
    assert res.status == Status.SOLVED_SATISFICING
    assert [a.action for a in res.plan.actions] == [move]
    assert [p.object() for p in res.plan.actions[0].actual_parameters] == [rooms[0], rooms[2]]
    assert up_valid(problem, res.plan)


def test_unsolvable_only_when_proved() -> None:
    for text in (ONE_WAY, TWO_STORES):
        problem = read(ROVER_DOMAIN, text)
        with OneshotPlanner(name="fast-downward-opt") as fd:  # UP's Fast Downward agrees
            assert fd.solve(problem).status == Status.UNSOLVABLE_PROVEN
        res = solve("explicable-ff", problem)
        assert res.status == Status.UNSOLVABLE_PROVEN and res.plan is None
        with AnytimePlanner(name="explicable-kstar", params={"k": 3}) as kstar:
            results = list(kstar.get_solutions(problem))
        assert [r.status for r in results] == [Status.UNSOLVABLE_PROVEN]
    # the one-way street needs FF's complete search: the goal is in reach relaxed
    task = Written.of(read(ROVER_DOMAIN, ONE_WAY)).task
    assert Relaxation(task).relaxed_plan(task.init) is not None


def test_a_tiny_time_limit_is_a_timeout_never_unsolvable() -> None:
    text = rover_problem(5, hidden=8, w=8, h=8)
    problem = read(ROVER_DOMAIN, text)
    statuses = set()
    for timeout in (1e-6, 1e-3, 0.02, 0.05, 0.2, 30.0):
        res = solve("explicable-ff", problem, timeout=timeout)
        statuses.add(res.status)
        assert res.status in (Status.TIMEOUT, Status.SOLVED_SATISFICING), timeout
        if res.plan is not None:
            assert up_valid(problem, res.plan)
        else:
            assert float(res.metrics["engine_internal_time"]) >= timeout
    assert statuses == {Status.TIMEOUT, Status.SOLVED_SATISFICING}
    with AnytimePlanner(name="explicable-kstar", params={"k": 2}) as kstar:
        results = list(kstar.get_solutions(problem, timeout=1e-3))
    assert results[-1].status in (Status.TIMEOUT, Status.SOLVED_OPTIMALLY,
                                  Status.SOLVED_SATISFICING)
    with pytest.raises(Exception, match="timeout must be a positive number"):
        solve("explicable-ff", problem, timeout=0)


@pytest.mark.parametrize("seed", [1, 4])
def test_kstar_returns_the_k_cheapest_plans(seed: int) -> None:
    problem = read(ROVER_DOMAIN, rover_problem(seed, hidden=2))
    optimum = fd_optimum(problem)
    with AnytimePlanner(name="explicable-kstar", params={"k": 6}) as kstar:
        results = list(kstar.get_solutions(problem, timeout=60))
    assert len(results) == 6
    assert [r.status for r in results[:-1]] == [Status.INTERMEDIATE] * 5
    costs = [int(r.metrics["cost"]) for r in results]
    assert costs[0] == optimum
    assert costs == sorted(costs)
    assert [int(r.metrics["rank"]) for r in results] == list(range(6))
    assert results[-1].status == (Status.SOLVED_OPTIMALLY if costs[-1] == optimum
                                  else Status.SOLVED_SATISFICING)
    plans = [tuple(str(a) for a in r.plan.actions) for r in results]
    assert len(set(plans)) == 6
    for r, cost in zip(results, costs, strict=True):
        assert up_cost(problem, r.plan) == cost
    # top-quality 1: every optimal plan, each of the optimal cost
    with AnytimePlanner(name="explicable-kstar", params={"quality": 1.0}) as kstar:
        optimal = list(kstar.get_solutions(problem, timeout=60))
    assert {int(r.metrics["cost"]) for r in optimal} == {optimum}
    assert optimal[-1].status == Status.SOLVED_OPTIMALLY
    k_optimal = sum(c == optimum for c in costs)
    assert len(optimal) >= k_optimal and (len(optimal) == k_optimal or k_optimal == 6)


def test_kstar_with_action_costs() -> None:
    problem = read(COSTS_DOMAIN, costs_problem("(on h l2)"))
    with AnytimePlanner(name="explicable-kstar", params={"k": 3}) as kstar:
        results = list(kstar.get_solutions(problem))
    costs = [int(r.metrics["cost"]) for r in results]
    assert costs[0] == fd_optimum(problem) == 8 and costs == sorted(costs)
    assert [up_cost(problem, r.plan) for r in results] == costs


def test_engine_parameters_are_checked(model_file: Path) -> None:
    with pytest.raises(Exception, match="k must be a whole number"):
        AnytimePlanner(name="explicable-kstar", params={"k": 0})
    with pytest.raises(Exception, match="not both"):
        AnytimePlanner(name="explicable-kstar", params={"k": 2, "quality": 1.5})
    with pytest.raises(Exception, match="needs a labelling model"):
        OneshotPlanner(name="explicable-ff-expd")
    with pytest.raises(Exception, match="not fitted"):
        OneshotPlanner(name="explicable-ff-expd", params={"model": ex.LabelModel()})
    with pytest.raises(Exception, match="unknown preset"):
        OneshotPlanner(name="explicable-ff-expd", params={"model": str(model_file),
                                                          "settings": "e9"})
    with pytest.raises(Exception, match="not found"):
        OneshotPlanner(name="explicable-ff-expd", params={"model": "/no/such.model"})


def rover_scenarios(n: int, seed: int) -> list[dict]:
    rng = random.Random(seed)
    return [generate_scenario(rng, max_hidden=4, min_hidden=2) for _ in range(n)]


def test_ff_expd_on_rover_problems_read_by_up(model_file: Path) -> None:
    model = ex.load_model(model_file)
    for sc in rover_scenarios(3, 7):
        text = problem_pddl(sc, goal="agent")
        problem = read(ROVER_DOMAIN, text)
        goal = public_goal(sc)
        own_problem = ex.load_problem(ROVER_DOMAIN, text)
        for settings in (None, "e3", {"weights": "theta=4,beta=0", "policies": 2}):
            res = solve("explicable-ff-expd", problem, timeout=60, model=str(model_file),
                        public_goal=goal, settings=settings)
            assert res.status == Status.SOLVED_SATISFICING, res.log_messages
            assert up_valid(problem, res.plan)
            # the toolkit's own FF-EXPD (its Python API) on the PDDL texts: the same plan,
            # the same predicted measures
            own = ex.plan(own_problem, "ff-expd", model=model, public_goal=goal,
                          settings=ex.ExpdSettings(**settings) if isinstance(settings, dict)
                          else settings)
            assert Written.of(problem).action_names(res.plan) == list(own.actions)
            assert float(res.metrics["theta_hat"]) == pytest.approx(own.theta_hat, abs=1e-6)
            assert float(res.metrics["beta_hat"]) == pytest.approx(own.beta_hat, abs=1e-6)
    # a fitted model in memory works as its file does
    by_object = solve("explicable-ff-expd", problem, model=model, public_goal=goal)
    by_file = solve("explicable-ff-expd", problem, model=str(model_file), public_goal=goal)
    assert [str(a) for a in by_object.plan.actions] == [str(a) for a in by_file.plan.actions]


def test_kstar_candidates_with_the_models_measures(model_file: Path) -> None:
    """top-k + EXPD-SELECT in UP: K*'s plans with the model's θ̂ and β̂, as the Python API
    computes them on the original PDDL."""
    model = ex.load_model(model_file)
    sc = rover_scenarios(1, 9)[0]
    text = problem_pddl(sc, goal="agent")
    problem = read(ROVER_DOMAIN, text)
    goal = public_goal(sc)
    own_problem = ex.load_problem(ROVER_DOMAIN, text)
    with AnytimePlanner(name="explicable-kstar",
                        params={"k": 4, "model": model, "public_goal": goal}) as kstar:
        results = list(kstar.get_solutions(problem, timeout=60))
    assert len(results) == 4
    written = Written.of(problem)
    for r in results:
        own = ex.Plan(tuple(written.action_names(r.plan)), int(r.metrics["cost"]),
                      own_problem, public_goal=tuple(goal)).with_measures(model)
        assert float(r.metrics["theta_hat"]) == pytest.approx(own.theta_hat, abs=1e-6)
        assert float(r.metrics["beta_hat"]) == pytest.approx(own.beta_hat, abs=1e-6)


def test_ff_expd_public_goal_as_up_expressions(model_file: Path) -> None:
    sc = rover_scenarios(1, 8)[0]
    problem = read(ROVER_DOMAIN, problem_pddl(sc, goal="agent"))
    goal = public_goal(sc)
    by_text = solve("explicable-ff-expd", problem, model=str(model_file), public_goal=goal)
    fluents = {f.name: f for f in problem.fluents}
    exprs = []
    for atom in goal:
        pred, *args = atom.strip("()").split()
        exprs.append(fluents[pred](*(problem.object(a) for a in args)))
    by_expr = solve("explicable-ff-expd", problem, model=str(model_file), public_goal=exprs)
    assert by_expr.status == by_text.status == Status.SOLVED_SATISFICING
    assert [str(a) for a in by_expr.plan.actions] == [str(a) for a in by_text.plan.actions]
    # the whole goal as the public goal differs from the hidden goals' (a real parameter)
    whole = solve("explicable-ff-expd", problem, model=str(model_file))
    assert whole.status == Status.SOLVED_SATISFICING and up_valid(problem, whole.plan)
    bad = solve("explicable-ff-expd", problem, model=str(model_file),
                public_goal=["(no-such-atom l0)"])
    assert bad.status == Status.UNSUPPORTED_PROBLEM
    assert "no-such-atom" in bad.log_messages[0].message


def test_ff_expd_unsolvable_and_timeout(model_file: Path) -> None:
    for text in (ONE_WAY, TWO_STORES):
        res = solve("explicable-ff-expd", read(ROVER_DOMAIN, text), model=str(model_file))
        assert res.status == Status.UNSOLVABLE_PROVEN
    problem = read(ROVER_DOMAIN, rover_problem(5, hidden=8, w=8, h=8))
    res = solve("explicable-ff-expd", problem, timeout=1e-3, model=str(model_file))
    assert res.status in (Status.TIMEOUT, Status.SOLVED_SATISFICING)


def _python_blocks(path: Path, section: str | None = None) -> list[str]:
    text = path.read_text(encoding="utf-8")
    if section is not None:  # the blocks of one ``## section`` only
        text = text.split(f"## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_docs_examples_run(tmp_path: Path, model_file: Path, monkeypatch) -> None:
    """The README's and docs/unified-planning.md's examples run as written, on a rover
    problem whose goal has the atoms they name."""
    root = Path(__file__).resolve().parents[1]
    cells = [(x, y) for y in range(4) for x in range(4)]
    adj = " ".join(f"(adj l{y * 4 + x} l{(y + dy) * 4 + x + dx})" for x, y in cells
                   for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= x + dx < 4 and 0 <= y + dy < 4)
    objs = " ".join(f"l{i}" for i in range(16))
    (tmp_path / "domain.pddl").write_text(ROVER_DOMAIN)
    (tmp_path / "problem.pddl").write_text(
        f"(define (problem docs) (:domain rover) (:objects {objs} - cell)\n"
        f"  (:init (at l5) {adj} (resource-at l9) (storage-empty l0))\n"
        f"  (:goal (and (stored l0) (observed l3) (visited l12))))\n")
    (tmp_path / "rover.model").write_bytes(model_file.read_bytes())
    monkeypatch.chdir(tmp_path)
    readme = _python_blocks(root / "README.md", "From unified-planning")
    docs = _python_blocks(root / "docs" / "unified-planning.md")
    assert len(readme) == 1 and len(docs) >= 2
    for code in (*readme, *docs):
        namespace: dict = {"__name__": "docs"}
        exec(compile(code, "example", "exec"), namespace)
        if "result" in namespace:  # the blocks that plan
            assert namespace["result"].status == Status.SOLVED_SATISFICING

"""The model-based human with several tasks on the rover, against the rover's own
simulated human (spec 3.2 vs 3.4): the same exact distances, the same labels where the
two rules must agree."""

from __future__ import annotations

from explicable.datasets.labeller import ModelBasedLabeller
from explicable.datasets.rover import generate
from explicable.domains import BUILTIN
from explicable.domains.rover.scenario import Scenario
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import apply_action, board, initial_state

ROVER = BUILTIN["rover"].read_text()
TASKS = ["stored=STORE", "observed=OBSERVE"]


def test_rover_distances_and_the_rules_that_must_agree():
    n_steps = 0
    for rec in generate(25, max_hidden=3, seed=11):
        lab = ModelBasedLabeller(ROVER, rec.problem, TASKS, goal_atoms=rec.public_goal,
                                 ties="none")
        got = lab.label(rec.plan)
        scenario = Scenario.from_json(rec.scenario)
        solver, b = Solver(scenario.grid), board(tuple(scenario.grid))
        s = initial_state(scenario)
        states = lab.states(rec.plan)
        assert lab.distance(states[0]) == solver.public_cost(s)
        assert got[0].current == {"START"}
        for i, action in enumerate(rec.plan, 1):
            s = apply_action(b, s, action)
            # the model-based human's d is the rover solver's exact P
            assert lab.distance(states[i]) == solver.public_cost(s)
            mine, theirs = got[i], rec.labels[i]
            schema = action[1:].split()[0]
            if lab.distance(states[i]) >= lab.distance(states[i - 1]):
                assert mine.key() == theirs.key() == "-/-"  # rule 1 of both
            elif schema == "unload":
                assert mine.current == theirs.current == {"STORE"}
            elif schema == "observe":
                assert mine.current == theirs.current == {"OBSERVE"}
            elif schema == "load":  # no goal part names COLLECT: loading serves STORE
                assert theirs.current == {"COLLECT"} and mine.current == {"STORE"}
            n_steps += 1
    assert n_steps > 300

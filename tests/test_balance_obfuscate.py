"""The balanced planner (explicable plan or optimal plan + explanation) and FF-EXPD's
obfuscating objective."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate
from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.errors import InputError
from explicable.experiments.common import rover_truth
from explicable.explain.balanced import choose
from explicable.features import tail_augmenter
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import ff
from explicable.synthesis import ff_expd

EXE = str(Path(sys.executable).with_name("explicable"))
ROVER = Path(__file__).parents[1] / "src/explicable/domains/rover/domain.pddl"
BLOCKS = Path(__file__).parents[1] / "src/explicable/domains/blocks"


def test_choose_weighs_cost_against_explanation():
    assert choose(10, 6, 2, 1.0).chosen == "explain"        # 6 + 2 < 10
    assert choose(10, 6, 2, 2.0).chosen == "explicable"     # 6 + 4 = 10: a tie stays explicable
    assert choose(10, 6, 2, 3.0).chosen == "explicable"
    assert choose(6, 6, 3, 0.0).chosen == "explicable"      # the explicable plan is optimal
    c = choose(10, 6, 1, 0.5)
    assert c.scores == {"explicable": 10, "explain": 6.5} and "6.5" in c.reason
    for bad in (-1, float("nan"), float("inf")):  # NaN and inf passed, as "explicable"
        with pytest.raises(InputError, match="--explanation-cost must be a number >= 0"):
            choose(10, 6, 1, bad)


@pytest.fixture(scope="module")
def rover_model(tmp_path_factory):
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=21), augment=tail_augmenter(copies=1))
    path = tmp_path_factory.mktemp("model") / "rover.model"
    m.save(path)
    return m, path


def test_obfuscated_plans_are_valid_bounded_and_less_explicable(rover_model):
    m, _ = rover_model
    rng = random.Random(4)
    obf, ffs = [], []
    for _ in range(5):
        sc = generate_scenario(rng, max_hidden=6, min_hidden=1)
        task = scenario_task(sc)
        base = ff.solve(task)
        res = ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY, objective="obfuscate")
        # valid against the scenario's own PDDL, the whole goal (hidden goals too)
        check = validate(ground_texts(ROVER.read_text(), problem_pddl(sc)), res.names)
        assert check.valid, check.reason
        assert res.report.objective == "obfuscate" and res.report.weights["theta"] == -4.0
        assert len(res.plan) <= res.report.length_bound == int(1.5 * len(base.plan))
        obf.append(rover_truth(sc, res.names)[0])
        ffs.append(rover_truth(sc, base.names)[0])
    assert sum(obf) < sum(ffs)


def test_negative_weights_obfuscate_and_tight_bound_falls_back_to_ff(rover_model):
    m, _ = rover_model
    sc = generate_scenario(random.Random(7), max_hidden=4, min_hidden=2)
    task = scenario_task(sc)
    res = ff_expd.solve(task, m, public_goal(sc), "theta=0,beta=-2", length_ratio=1.0)
    assert res.report.objective == "obfuscate" and res.report.weights["beta"] == -2.0
    assert len(res.plan) <= res.report.ff_length
    assert validate(task, res.plan).valid
    with pytest.raises(InputError, match="cost must be >= 0"):
        ff_expd.parse_weights("cost=-1")
    with pytest.raises(InputError, match="at least 1"):
        ff_expd.solve(task, m, public_goal(sc), objective="obfuscate", length_ratio=0.5)
    for bad in ("theta=nan", "cost=inf"):  # accepted: a NaN score, or "unsolvable"
        with pytest.raises(InputError, match="must be a finite number"):
            ff_expd.parse_weights(bad)
    for ratio in (float("nan"), float("inf")):  # a ValueError / OverflowError traceback
        with pytest.raises(InputError, match="at least 1"):
            ff_expd.solve(task, m, public_goal(sc), objective="obfuscate", length_ratio=ratio)


def test_cli_obfuscate(rover_model, tmp_path):
    _, path = rover_model
    sc = generate_scenario(random.Random(9), max_hidden=3, min_hidden=2)
    prob = tmp_path / "p.pddl"
    prob.write_text(problem_pddl(sc))
    args = [EXE, "plan", str(ROVER), str(prob), "--planner", "ff-expd", "--model", str(path),
            "--objective", "obfuscate", "--length-bound", "1.2", "--json"]
    for a in public_goal(sc):
        args += ["--public-goal", a]
    out = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    obj = json.loads(out.stdout)
    assert obj["objective"] == "obfuscate" and obj["obfuscation_guard"] in ("kept", "ff")
    assert obj["length"] <= obj["length_bound"] == int(1.2 * obj["ff_length"])


@pytest.fixture(scope="module")
def blocks_model(tmp_path_factory):
    from explicable.datasets.blocks import generate as blocks_generate

    m = LabelModel(cv=False, seed=0)
    m.fit(blocks_generate("train", 0)[::300])
    path = tmp_path_factory.mktemp("model") / "blocks.model"
    m.save(path)
    return path


@pytest.mark.slow
def test_cli_balanced_blocks(blocks_model, tmp_path):
    from explicable.datasets.blocks import test_problems

    prob = tmp_path / "p.pddl"
    prob.write_text(test_problems(0)[4].problem)   # OPT costs 4, explained by one lift cost
    base = [EXE, "plan", str(BLOCKS / "domain.pddl"), str(prob), "--planner", "balanced",
            "--model", str(blocks_model), "--human-domain", str(BLOCKS / "human_domain.pddl")]
    choices = {}
    for c in ("0", "100"):
        out = subprocess.run([*base, "--explanation-cost", c, "--json"], capture_output=True,
                             text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        obj = json.loads(out.stdout)
        choices[c] = obj["choice"]
        assert obj["optimal_cost"] == 4
        assert obj["optimal_explanation"] == ["(lift-cost b3) is 5, not 1"]
        assert obj["scores"]["explain"] == 4 + float(c) * 1
        assert obj["cost"] == (obj["optimal_cost"] if obj["choice"] == "explain"
                               else obj["explicable_cost"])
    assert choices["0"] == "explain"
    assert choices["100"] == "explicable"
    text = subprocess.run([*base, "--explanation-cost", "0"], capture_output=True, text=True,
                          timeout=300)
    assert "; explain: " in text.stdout and ";   (lift-cost b3) is 5, not 1" in text.stdout
    missing = subprocess.run(base[:-2] + ["--explanation-cost", "1"], capture_output=True,
                             text=True, timeout=60)
    assert missing.returncode == 2 and "--human-domain" in missing.stderr

"""Drawing blocks-world plans."""

from __future__ import annotations

import pytest

from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains.blocks.render import draw, states_of, table_slots
from explicable.domains.blocks.scenario import TASK, Scenario, human_domain_text, problem_pddl
from explicable.errors import InputError
from explicable.labels.records import Record

EXAMPLE = Scenario((("l2", "l1"), ("h",)), frozenset({"h"}), 3)
PLAN = ["(unstack l1 l2)", "(stack l1 h)", "(pick-up l2)", "(stack l2 l1)"]


def record(plan=PLAN, labelled=True) -> Record:
    problem = problem_pddl(EXAMPLE)
    labels = ModelBasedLabeller(human_domain_text(), problem, TASK).label(plan) \
        if labelled else None
    return Record(id="blocks-example", domain="blocks", plan=list(plan), tasks=[TASK],
                  problem=problem, scenario=EXAMPLE.to_json(), public_goal=["(tower-built)"],
                  labels=labels, source="simulated")


def test_states_and_stable_table_places():
    states = states_of(record())
    assert states[0] == ([["h"], ["l2", "l1"]], None)
    assert states[1] == ([["h"], ["l2"]], "l1")
    assert states[-1] == ([["h", "l1", "l2"]], None)
    slots = table_slots(states, [list(s) for s in EXAMPLE.stacks])
    assert slots[0] == {0: ["l2", "l1"], 1: ["h"]}  # the scenario's order
    assert slots[1] == {0: ["l2"], 1: ["h"]}
    assert slots[2] == {0: ["l2"], 1: ["h", "l1"]}  # h stays where it was
    assert slots[3] == {1: ["h", "l1"]}
    assert slots[4] == {1: ["h", "l1", "l2"]}
    # a block put down takes the leftmost free place
    down = states_of(record(["(unstack l1 l2)", "(put-down l1)"], labelled=False))
    assert table_slots(down, [list(s) for s in EXAMPLE.stacks])[2] == \
        {0: ["l2"], 1: ["h"], 2: ["l1"]}


def test_draw_png_and_svg(tmp_path):
    png = tmp_path / "plan.png"
    draw(record(), png, index=3)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    svg = tmp_path / "plan.svg"
    draw(record(labelled=False), svg)
    text = svg.read_text()
    assert "<svg" in text and "unstack l1 l2" in text


def test_draw_rejects_bad_input(tmp_path):
    with pytest.raises(InputError, match="png or .svg"):
        draw(record(), tmp_path / "plan.jpg")
    with pytest.raises(InputError, match="step 2"):
        draw(record(["(unstack l1 l2)", "(unstack l1 l2)"], labelled=False),
             tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()

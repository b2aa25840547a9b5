"""docs/tutorial.md runs as written: every ```python block, in order, in one namespace, in a
fresh folder (the blocks check their own results with asserts)."""

from __future__ import annotations

import re
import time
from pathlib import Path

from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import PlanValidator, get_environment

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"


def blocks(text: str) -> list[tuple[int, str]]:
    """The ```python blocks of a Markdown text with the line each starts on."""
    out = []
    for m in re.finditer(r"^```python\n(.*?)^```$", text, flags=re.S | re.M):
        out.append((text.count("\n", 0, m.start()) + 2, m.group(1)))
    return out


def test_the_block_reader_finds_blocks_and_their_lines():
    text = "# t\n\n```python\nx = 1\n```\n\n```sh\nls\n```\n```python\ny = x\n```\n"
    assert blocks(text) == [(4, "x = 1\n"), (11, "y = x\n")]


def test_every_block_of_the_tutorial_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    found = blocks(TUTORIAL.read_text(encoding="utf-8"))
    assert len(found) >= 10
    namespace: dict = {"__name__": "tutorial"}
    start = time.perf_counter()
    for line, code in found:
        exec(compile(code, f"{TUTORIAL}:{line}", "exec"), namespace)
    elapsed = time.perf_counter() - start
    out = capsys.readouterr().out
    # what the tutorial shows: the invalid step, the unsolvable walled problem, the fact
    assert "2 " in out and "unsolvable" in out and "(adj c1 c2) holds initially" in out
    assert (tmp_path / "plans.jsonl").exists() and (tmp_path / "secret.plan").exists()
    assert elapsed < 120, f"the tutorial took {elapsed:.0f} s"
    # an independent check: unified-planning's reader and validator accept the plan file the
    # tutorial wrote (FF-EXPD's, for the problem with the secret visit)
    (tmp_path / "secret.pddl").write_text(namespace["secret"].problem_text)
    get_environment().credits_stream = None
    reader = PDDLReader()
    problem = reader.parse_problem(str(tmp_path / "courier.pddl"), str(tmp_path / "secret.pddl"))
    plan = reader.parse_plan(problem, str(tmp_path / "secret.plan"))
    assert len(plan.actions) == len(namespace["expd"].actions)
    with PlanValidator(name="sequential_plan_validator") as validator:
        assert validator.validate(problem, plan).status == ValidationResultStatus.VALID

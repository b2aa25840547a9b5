"""The command line's help texts: plain text, an experiment list from the registry, E3's
setting named right, every option explained; counts in words; ``python -m explicable``."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

from explicable import cli
from explicable.commands import reproduce
from explicable.experiments import registry
from explicable.wording import plain, plural
from pddl_cases import ROVER_DOMAIN, rover_problem, write

EXE = str(Path(sys.executable).with_name("explicable"))
#: reStructuredText's inline markup, which a terminal shows raw
MARKUP = re.compile(r"``|:(class|func|mod|meth|data|attr):`")


def run(*argv: str, module: bool = False) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "explicable", *argv] if module else [EXE, *argv]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """Every (sub-)parser of the command line with its command words."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from parsers(sub, (*path, name))


def test_no_help_text_shows_markup_and_every_argument_has_help():
    for path, parser in parsers(cli.build_parser()):
        text = parser.format_help()
        assert not MARKUP.search(text), f"explicable {' '.join(path)} --help: {text}"
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._SubParsersAction) \
                    or action.help == argparse.SUPPRESS:
                continue
            assert action.help, f"explicable {' '.join(path)}: {action.dest} has no help"
    top = cli.build_parser().format_help()
    assert "Explicable and predictable robot task plans" in top
    assert "The ``explicable`` command line" not in top


def test_reproduce_names_the_registrys_experiments(monkeypatch):
    names = registry.names()
    assert names[:8] == ("E1", "E2", "E3", "E4", "E5", "E6", "E7", "E8")
    text = cli.build_parser("reproduce")._subparsers._group_actions[0] \
        .choices["reproduce"].format_help()
    assert f"Run the experiments {names[0]}-{names[-1]}." in text
    assert f"(of {names[0]}-{names[-1]};" in " ".join(text.split())
    monkeypatch.setattr(registry, "names", lambda: ("E1", "E3", "E10"))
    assert reproduce.experiment_names() == "E1, E3, E10"
    monkeypatch.setattr(registry, "names", lambda: ("E2", "E3", "E4", "E5"))
    assert reproduce.experiment_names() == "E2-E5"


def test_plan_help_names_e3s_setting_right():
    plan = cli.build_parser("plan")._subparsers._group_actions[0].choices["plan"]
    helps = {a.option_strings[0]: a.help % {} for a in plan._actions if a.option_strings}
    assert "E3's setting is --weights theta=4,beta=0 --policies 2 --detours --improve " \
        "--optimal" in " ".join(helps["--policies"].split())
    for flag in ("--fallback-lookahead", "--beam"):
        assert "not part of E3's setting" in helps[flag], flag
    for flag in ("--detours", "--improve", "--optimal"):
        assert "(E3's setting;" in helps[flag], flag
    assert helps["--time-limit"].startswith("stop the search after S seconds")
    assert helps["--node-limit"].startswith("stop the search after N expanded nodes")


def test_counts_and_plain_text():
    assert [plural(n, "plan") for n in (0, 1, 2)] == ["0 plans", "1 plan", "2 plans"]
    assert plural(1, "candidate") == "1 candidate"
    assert plural(3, "body", "bodies") == "3 bodies"
    assert plain("``--jobs N`` and :class:`~explicable.api.Plan` or "
                 ":func:`the planner <explicable.api.plan>`") \
        == "--jobs N and Plan or the planner"


def test_python_m_explicable_is_the_console_script(tmp_path):
    dom = write(tmp_path, "d.pddl", ROVER_DOMAIN)
    prob = write(tmp_path, "p.pddl", rover_problem(1))
    for argv in (("--version",), ("plan", dom, prob), ("validate", dom, prob, dom)):
        a, b = run(*argv), run(*argv, module=True)
        assert (a.returncode, a.stdout, a.stderr) == (b.returncode, b.stdout, b.stderr), argv
    ok = run("plan", dom, prob, module=True)
    assert ok.returncode == 0 and ok.stdout.rstrip().endswith("(unit cost)")
    (tmp_path / "plan.txt").write_text(ok.stdout)
    valid = run("validate", dom, prob, str(tmp_path / "plan.txt"), module=True)
    assert valid.returncode == 0
    n = len([line for line in ok.stdout.splitlines() if line.startswith("(")])
    assert valid.stdout.startswith(f"plan valid: {plural(n, 'step')}, cost")
    bad = run("plan", str(tmp_path / "none.pddl"), prob, module=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert bad.stderr.startswith("error: ") and "domain file not found" in bad.stderr
    helped = run("--help", module=True)
    assert helped.returncode == 0 and helped.stdout.startswith("usage: explicable ")


def test_validate_says_one_step(tmp_path):
    courier = Path(__file__).resolve().parents[1] / "docs" / "tutorial" / "courier.pddl"
    prob = write(tmp_path, "p.pddl", "(define (problem one) (:domain courier) (:objects c0 c1 "
                 "- cell p1 - pkg) (:init (at c0) (adj c0 c1) (pkg-at p1 c0) (free)) "
                 "(:goal (visited c1)))")
    (tmp_path / "one.plan").write_text("(move c0 c1)\n")
    proc = run("validate", str(courier), prob, str(tmp_path / "one.plan"))
    assert proc.returncode == 0 and proc.stdout == "plan valid: 1 step, cost 1\n"

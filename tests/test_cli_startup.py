"""The command line's start-up: ``explicable plan`` imports its own sub-command only, and
none of the heavy libraries the planning core does not use (the learned model's CRFsuite,
joblib and NumPy, SciPy, matplotlib, the labelling app's FastAPI)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from explicable.cli import COMMANDS, requested_command
from pddl_cases import ROVER_DOMAIN, rover_problem, write

HEAVY = ("numpy", "scipy", "joblib", "matplotlib", "pycrfsuite", "fastapi", "tqdm",
         "explicable.experiments", "explicable.crf", "explicable.features",
         "explicable.labelling", "explicable.datasets")

PROBE = """
import json, sys
from explicable.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exc:   # --help
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def loaded(*argv: str) -> tuple[int, list[str]]:
    proc = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True,
                          timeout=120)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out["code"], out["modules"]


@pytest.mark.parametrize("planner", ["ff", "opt"])
def test_plan_imports_no_heavy_library(tmp_path, planner):
    dom = write(tmp_path, "d.pddl", ROVER_DOMAIN)
    prob = write(tmp_path, "p.pddl", rover_problem(1, hidden=2))
    code, modules = loaded("plan", str(dom), str(prob), "--planner", planner,
                           "--out", str(tmp_path / "plan.txt"))
    assert code == 0 and (tmp_path / "plan.txt").read_text().strip()
    heavy = [m for m in modules if any(m == h or m.startswith(h + ".") for h in HEAVY)]
    assert heavy == []
    assert "explicable.commands.plan" in modules
    assert not [m for m in modules if m.startswith("explicable.commands.")
                and m != "explicable.commands.plan"]


def test_the_probe_sees_a_heavy_import():
    # the check can fail: ``reproduce --help`` names the registry's experiments
    code, modules = loaded("reproduce", "--help")
    assert code == 0
    assert "explicable.commands.reproduce" in modules and "explicable.experiments" in modules


def test_requested_command():
    assert requested_command(["plan", "d", "p"]) == "plan"
    assert requested_command(["--debug", "validate", "d"]) == "validate"
    assert requested_command(["--help"]) is None
    assert requested_command(["-h", "plan"]) is None
    assert requested_command(["bogus"]) is None
    assert requested_command([]) is None
    assert set(COMMANDS) >= {"plan", "validate", "train"}


def test_help_still_lists_every_command():
    proc = subprocess.run([sys.executable, "-m", "explicable.cli", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    assert all(name in proc.stdout for name in COMMANDS)

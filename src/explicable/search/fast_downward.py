"""Fast Downward's search binary (from the ``up-fast-downward`` wheel) as a planner.

The task is translated in-process with Fast Downward's full translation (see
:mod:`explicable.model.ground`; unlike the toolkit's task model it drops what the goal does
not need) and the SAS+ text is fed to the binary. The default search is A* with LM-cut, an
admissible heuristic; for tasks with axioms (LM-cut does not support them) A* with the
blind heuristic, and for conditional effects A* with h^max.
"""

from __future__ import annotations

import importlib.util
import io
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from explicable.errors import InputError
from explicable.model.ground import translate

#: Fast Downward's exit codes with an answer but no plan: the task proved unsolvable, an
#: incomplete search that ended without a plan, and a search stopped by its memory limit,
#: its time limit or both (any other code without a plan is a failure, e.g. a bad search)
UNSOLVABLE_CODE = 11
INCOMPLETE_CODE = 12
TIME_LIMIT_CODE = 23
LIMIT_CODES = (22, TIME_LIMIT_CODE, 24)

OPTIMAL = "astar(lmcut())"
OPTIMAL_AXIOMS = "astar(blind())"
OPTIMAL_CONDITIONAL = "astar(hmax())"
#: Fast Downward's ``lama-first`` alias (satisficing: LAMA's first iteration)
LAMA_FIRST = ("let(hlm, eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps("
              "lm_rhw()),pref=false),cost_type=one),let(hff, eval_modify_costs(ff(),"
              "cost_type=one),lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,"
              "reopen_closed=false)))")
#: Fast Downward's enforced hill-climbing with h^FF and helpful actions (FF's search)
EHC_FF = "let(h, ff(), ehc(h, preferred=[h]))"


@dataclass(frozen=True)
class FDResult:
    """Outcome of a Fast Downward run. ``plan`` is None when no plan was found."""

    plan: list[str] | None
    cost: int | None
    expanded: int | None
    time_s: float
    search_time_s: float | None
    exit_code: int
    solvable: bool | None  # False: proven unsolvable; None: unknown (limit hit)


def binary() -> Path:
    """The path of the ``downward`` search binary shipped in the ``up-fast-downward`` wheel."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise InputError("the up-fast-downward package is not installed")
    root = Path(next(iter(spec.submodule_search_locations)))
    path = root / "downward" / "builds" / "release" / "bin" / "downward"
    if not path.exists():
        raise InputError(f"Fast Downward binary not found at {path}")
    return path


def solve(domain_text: str, problem_text: str, search: str | None = None,
          time_limit: float | None = None, memory_limit_mb: int | None = 4096) -> FDResult:
    """Plan with Fast Downward; ``search`` defaults to an optimal configuration that
    supports the task (see :func:`optimal_search`)."""
    _, task, _ = translate(domain_text, problem_text, keep_unimportant=False)
    if search is None:
        search = optimal_search(task)
    out = io.StringIO()
    task.output(out)
    return solve_sas(out.getvalue(), search, time_limit, memory_limit_mb)


def optimal_search(sas_task) -> str:
    """The admissible A* configuration for a translated task: LM-cut, or the blind
    heuristic with axioms, or h^max with conditional effects."""
    if sas_task.axioms:
        return OPTIMAL_AXIOMS
    if any(cond for op in sas_task.operators for _, _, _, cond in op.pre_post):
        return OPTIMAL_CONDITIONAL
    return OPTIMAL


#: the longest wait for the search binary (seconds, 10 days): a longer time limit is no
#: limit in practice, and the wait's poll() takes at most 2^31 ms (an OverflowError)
MAX_WAIT_S = 864_000.0


def solve_sas(sas: str, search: str, time_limit: float | None = None,
              memory_limit_mb: int | None = 4096) -> FDResult:
    """Run the search binary on SAS+ text (``time_limit`` beyond :data:`MAX_WAIT_S` counts
    as that)."""
    if time_limit is not None:
        time_limit = min(time_limit, MAX_WAIT_S)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="explicable-fd-") as tmp:
        plan_file = Path(tmp) / "sas_plan"
        cmd = [str(binary()), "--search", search, "--internal-plan-file", str(plan_file)]
        if memory_limit_mb:
            import resource

            def limit() -> None:
                b = memory_limit_mb * 1024 * 1024
                resource.setrlimit(resource.RLIMIT_AS, (b, b))
        else:
            limit = None  # type: ignore[assignment]
        try:
            proc = subprocess.run(cmd, input=sas, capture_output=True, text=True, cwd=tmp,
                                  timeout=time_limit, preexec_fn=limit)
        except subprocess.TimeoutExpired:
            return FDResult(None, None, None, time.perf_counter() - start, None,
                            TIME_LIMIT_CODE, None)
        elapsed = time.perf_counter() - start
        plan = None
        cost = None
        if plan_file.exists():
            plan = [ln.strip() for ln in plan_file.read_text().splitlines()
                    if ln.strip() and not ln.startswith(";")]
            m = re.search(r"; cost = (\d+)", plan_file.read_text())
            cost = int(m.group(1)) if m else None
    out = proc.stdout
    m = re.search(r"Expanded (\d+) state", out)
    expanded = int(m.group(1)) if m else None
    m = re.search(r"Search time: ([\d.]+)s", out)
    search_time = float(m.group(1)) if m else None
    if cost is None:
        m = re.search(r"Plan cost: (\d+)", out)
        cost = int(m.group(1)) if m else None
    solvable = True if plan is not None else (
        False if proc.returncode == UNSOLVABLE_CODE else None)
    return FDResult(plan, cost, expanded, elapsed, search_time, proc.returncode, solvable)

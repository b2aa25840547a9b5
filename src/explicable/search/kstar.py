"""Candidate plans from the K* planner (``kstar-planner``): top-k and top-quality sets.

:func:`top_plans` runs K* (A* with the admissible LM-cut heuristic and Eppstein's
algorithm, Katz et al.) on a PDDL task and returns its plans cheapest first:

* ``k=N``: the ``N`` cheapest plans (top-k);
* ``quality=Q``: every plan whose cost is at most ``Q`` times the optimal cost (top-quality;
  ``Q = 1`` is every optimal plan), at most ``max_plans`` of them, cheapest first;
* ``unordered=True`` (with ``quality``): one plan per *set* of actions (plans that only
  order the same actions differently count once).

K* plans for the task as Fast Downward's translator leaves it, which drops the actions whose
effects no goal or precondition needs (a rover's ``observe`` of a cell nobody asked about):
plans that spend steps on such actions are not among the candidates.

Two limits keep a call bounded and both are reported in the result, never hidden: the
search's time limit (``time_limit`` seconds; :attr:`TopPlans.time_limit_hit`) and the cap on
the number of plans (``max_plans``; :attr:`TopPlans.cap_hit`, meaning more plans within the
bound may exist). The K* driver runs the search as a child process; its own overall limit is
the search's plus :func:`driver_limit`'s slack, so the search stops by itself and writes
its plans before the driver would kill it (``plan_topq`` of ``kstar-planner`` gives both
the same limit, which can kill a search while it writes).

:func:`explicable.datasets.candidates.candidate_records` turns the plans into dataset
records (``source: "kstar"``) for ``explicable score`` and ``explicable select``. Results are cached per task and settings
within a process, so the experiments' variants of one problem share one K* call.
:func:`top_plans` may be called from several threads at once: K*'s searches wait on
system calls far more than they compute, so a few in parallel take about the time of one.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from explicable.errors import InputError, NoPlanError
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.model.task import normalize_action
from explicable.search.fast_downward import MAX_WAIT_S
from explicable.wording import plural

#: K*'s C ints: the highest cost bound it computes, and (its parser refuses 2^31 - 1) the
#: most plans it is asked for
_KSTAR_INT_MAX = 2**31 - 1
_KSTAR_MAX_PLANS = 10**9

#: the project's translator redirects the process's output while it runs, so one thread at a
#: time grounds (K* itself runs in child processes, as many at once as callers like)
_GROUND_LOCK = threading.Lock()
#: the default cap on the number of plans and the default search time limit (seconds)
DEFAULT_MAX_PLANS = 1000
DEFAULT_TIME_LIMIT = 60.0
#: K*'s search configuration: the settings of ``kstar-planner``'s own ``plan_topq`` /
#: ``plan_unordered_topq`` (LM-cut, structural symmetries; stubborn sets when unordered)
_SYMMETRIES = ("sym=structural_symmetries(time_bound=0,search_symmetries=oss,"
               "stabilize_initial_state=false,keep_operator_symmetries=true)")
_HEURISTIC = "lmcut(transform=undo_to_origin())"
#: how far K*'s A* grows its explored part between two rounds of Eppstein's algorithm (in
#: per cent of the part so far; K*'s defaults: 1 and 5). Larger steps mean far fewer
#: rounds, each with a fixed overhead of timers and log lines: on rover problems whose next
#: cost level lies far away, 4 rounds instead of ~770 and 0.6 s instead of 3 s. The plans
#: are the same (the step size is an efficiency setting of K*, not part of its answer).
_STEPS = "openlist_inc_percent_lb=100, openlist_inc_percent_ub=200"
_UNORDERED_PRUNING = ("pruning=limited_pruning(pruning=atom_centric_stubborn_sets("
                      "use_sibling_shortcut=true, atom_selection_strategy=quick_skip))")


@dataclass(frozen=True)
class TopPlans:
    """K*'s plans for one task, cheapest first, and how the search ended.

    ``plans`` are tuples of ground actions in the plan format (``(navigate l0 l1)``);
    ``costs`` their costs. ``time_limit_hit``: the search stopped at its time limit (the
    plans are the cheapest it had found). ``cap_hit``: it stopped at the cap on the number
    of plans (``max_plans``, or ``k``), so more plans within the bound may exist.
    ``complete``: neither, so these are all the plans within the bound.
    """

    plans: tuple[tuple[str, ...], ...]
    costs: tuple[int, ...]
    mode: str
    bound: float
    max_plans: int
    time_limit: float
    time_limit_hit: bool
    cap_hit: bool
    time_s: float

    @property
    def complete(self) -> bool:
        return not (self.time_limit_hit or self.cap_hit)

    @property
    def optimal_cost(self) -> int | None:
        """The cost of the cheapest plan (optimal: K*'s first plan is A*'s), or None."""
        return self.costs[0] if self.costs else None

    def summary(self) -> str:
        """One line: how many plans, their costs and which limit (if any) stopped K*."""
        if not self.plans:
            return "no plans"
        lo, hi = self.costs[0], self.costs[-1]
        span = f"cost {lo}" if lo == hi else f"costs {lo}-{hi}"
        why = []
        if self.cap_hit:
            why.append(f"stopped at the cap of {plural(self.max_plans, 'plan')} (more may "
                       "exist)")
        if self.time_limit_hit:
            why.append(f"stopped at the time limit of {self.time_limit:g} s "
                       "(the cheapest plans found so far)")
        tail = "; ".join(why) if why else "complete (every plan within the bound)"
        return f"{plural(len(self.plans), 'plan')} ({span}) in {self.time_s:.2f} s; {tail}"


def driver_limit(time_limit: float) -> int:
    """The K* driver's overall limit (whole seconds) for a search limit of ``time_limit``
    seconds: the search's limit plus slack for translation, preprocessing and writing the
    plans (10 s plus half the search's limit), so the search always ends first."""
    return int(math.ceil(time_limit + 10.0 + 0.5 * time_limit))


def _check_settings(k: int | None, quality: float | None, unordered: bool,
                    time_limit: float, max_plans: int) -> None:
    if (k is None) == (quality is None):
        raise InputError("give exactly one of --k N (top-k) and --quality Q (top-quality)")
    if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 1):
        raise InputError(f"--k must be a whole number >= 1, not {k!r}")
    if quality is not None and not (math.isfinite(quality) and quality >= 1.0):
        raise InputError(f"--quality must be a number >= 1 (a multiple of the optimal "
                         f"cost), not {quality!r}")
    if unordered and quality is None:
        raise InputError("--unordered needs --quality Q (K*'s unordered planner is "
                         "top-quality only)")
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise InputError(f"--time-limit must be a positive number of seconds, not "
                         f"{time_limit!r}")
    if isinstance(max_plans, bool) or not isinstance(max_plans, int) or max_plans < 1:
        raise InputError(f"--max-plans must be a whole number >= 1, not {max_plans!r}")


def _search_config(k: int | None, quality: float | None, unordered: bool,
                   time_limit: float, max_plans: int) -> str:
    cap = max_plans if k is None else min(k, max_plans)
    stop = [f"k={cap}"]
    if quality is not None:
        stop.insert(0, f"q={quality!r}")
    stop.append(f"max_time={time_limit!r}")
    extra = f", {_UNORDERED_PRUNING}" if unordered else ""
    return (f"kstar({_HEURISTIC}, {', '.join(stop)}, "
            f"find_unordered_plans={'true' if unordered else 'false'}, "
            f"{_STEPS}, dump_plan_files=false, json_file_to_dump=plans.json, symmetries=sym"
            f"{extra})")


def _run_kstar(domain_text: str, problem_text: str, config: str, time_limit: float
               ) -> tuple[int | None, str, str, list[dict[str, Any]] | None]:
    """Run K*'s driver in a fresh folder (it writes its intermediate files into the
    current one): ``(exit code or None when killed, stdout, stderr, plans or None when its
    plan file is missing or cut short)``."""
    from kstar_planner.planners import default_build_args

    limit = driver_limit(time_limit)
    with tempfile.TemporaryDirectory(prefix="explicable-kstar-") as tmp:
        folder = Path(tmp)
        (folder / "domain.pddl").write_text(domain_text, encoding="utf-8")
        (folder / "problem.pddl").write_text(problem_text, encoding="utf-8")
        cmd = [sys.executable, "-B", "-m", "kstar_planner.driver.main", *default_build_args,
               "--overall-time-limit", f"{limit}s", "domain.pddl", "problem.pddl",
               "--symmetries", _SYMMETRIES, "--search", config]
        code, out, err = run_process_group(cmd, folder, limit + 10)
        plans = None
        path = folder / "plans.json"
        if path.is_file():
            try:
                plans = json.loads(path.read_text(encoding="utf-8"))["plans"]
            except (json.JSONDecodeError, KeyError, TypeError):
                plans = None
    return code, out, err, plans


def run_process_group(cmd: list[str], cwd: Path, timeout: float) -> tuple[int | None, str, str]:
    """Run ``cmd`` in its own process group: ``(exit code or None when it was killed at
    ``timeout``, stdout, stderr)``. On the timeout, an interrupt or any error the whole
    group is killed: the driver's search process with it, which would run on orphaned."""
    proc = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
        return proc.returncode, out, err
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        out, _ = proc.communicate()
        return None, out or "", ""
    except BaseException:
        _kill_group(proc)
        proc.communicate()
        raise
    finally:
        if proc.poll() is None:
            _kill_group(proc)


def _kill_group(proc: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)


def _first_error_line(err: str, out: str) -> str:
    for text in (err, out):
        for line in text.splitlines():
            line = line.strip()
            if line and ("error" in line.lower() or "reason" in line.lower()):
                return line
    return (err.strip().splitlines() or ["(no message)"])[-1]


def top_plans(domain_text: str, problem_text: str, *, k: int | None = None,
              quality: float | None = None, unordered: bool = False,
              time_limit: float = DEFAULT_TIME_LIMIT, max_plans: int = DEFAULT_MAX_PLANS,
              domain_name: str = "domain", problem_name: str = "problem") -> TopPlans:
    """K*'s plans for a PDDL task (see the module's description), cheapest first.

    The task is parsed and grounded by the project's translator first, so a bad file gets
    an :class:`InputError` naming it; every plan K* returns is validated on that task.
    Raises :class:`NoPlanError` when K* finds no plan: the task is unsolvable (K*'s A*
    search with an admissible heuristic exhausted it) or the time limit came first.
    """
    _check_settings(k, quality, unordered, time_limit, max_plans)
    # a longer limit is none in practice; the driver's wait cannot take more (an
    # OverflowError) and K* counts plans in C ints
    time_limit = min(float(time_limit), MAX_WAIT_S)
    return _top_plans(domain_text, problem_text, k, quality, unordered, time_limit,
                      min(int(max_plans), _KSTAR_MAX_PLANS), domain_name, problem_name)


@lru_cache(maxsize=32)
def _top_plans(domain_text: str, problem_text: str, k: int | None, quality: float | None,
               unordered: bool, time_limit: float, max_plans: int, domain_name: str,
               problem_name: str) -> TopPlans:
    with _GROUND_LOCK:
        task = ground_texts(domain_text, problem_text, domain_name=domain_name,
                            problem_name=problem_name)
    config = _search_config(k, quality, unordered, time_limit, max_plans)
    t0 = time.perf_counter()
    code, out, err, raw = _run_kstar(domain_text, problem_text, config, time_limit)
    elapsed = time.perf_counter() - t0
    timed_out = (code is None or "search::time limit" in out
                 or code in (2, 3, 21, 23, 24))
    if raw is None or not raw:
        if timed_out:
            raise NoPlanError(f"{problem_name}: no plan found: K* reached its time limit "
                              f"of {time_limit:g} s")
        if code in (0, 11, 12) and "Search stopped without finding a solution" in out:
            raise NoPlanError(f"{problem_name}: no plan found: the task is unsolvable "
                              "(K*'s complete A* search found none)")
        if code == 10:
            raise NoPlanError(f"{problem_name}: no plan found: the task is unsolvable "
                              "(proved by the translator)")
        raise InputError(f"K* failed (exit code {code}): {_first_error_line(err, out)}",
                         problem_name)
    pairs = []
    for item in raw:
        actions = tuple(normalize_action(a) for a in item["actions"])
        check = validate(task, actions)
        if not check.valid:  # a bug of K* or of the translators, never the user's
            raise RuntimeError(f"K* returned an invalid plan for {problem_name}: "
                               f"{check.reason}")
        if check.cost != int(item["cost"]):
            raise RuntimeError(f"K* gives a plan for {problem_name} cost {item['cost']}, "
                               f"the task {check.cost}")
        pairs.append((int(check.cost), actions))
    pairs.sort(key=lambda p: p[0])  # stable: K*'s own order among equal costs
    if quality is not None and pairs and quality * pairs[0][0] > _KSTAR_INT_MAX:
        # K*'s bound overflowed: it stopped after the optimal plans, "complete"
        raise InputError(f"--quality {quality:g} times the optimal cost {pairs[0][0]} is "
                         f"more than K*'s costs reach ({_KSTAR_INT_MAX})", problem_name)
    cap = max_plans if k is None else min(k, max_plans)
    mode = "topk" if k is not None else ("unordered-topq" if unordered else "topq")
    bound = float(k) if k is not None else float(quality)  # type: ignore[arg-type]
    return TopPlans(plans=tuple(p for _, p in pairs), costs=tuple(c for c, _ in pairs),
                    mode=mode, bound=bound, max_plans=cap, time_limit=time_limit,
                    time_limit_hit=bool(timed_out), cap_hit=len(pairs) >= cap,
                    time_s=elapsed)


def clear_cache() -> None:
    """Forget the cached results of :func:`top_plans` (for timing a fresh call)."""
    _top_plans.cache_clear()

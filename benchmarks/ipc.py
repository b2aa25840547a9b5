"""The planning core on IPC benchmarks, against Fast Downward and pyperplan in one run.

Usage::

    .venv/bin/python benchmarks/ipc.py BENCH_DIR [--domains a,b,...] [--first N]
        [--skip K] [--time-limit S] [--planners ff,opt,...] [--out RESULTS.jsonl]

``BENCH_DIR`` is a local copy of the collection of Fast Downward's benchmarks
(``aibasel/downward-benchmarks``, one folder a domain); the project neither ships nor
downloads it. The first ``N`` problems (by file name) of each chosen domain, less the first
``K`` of them with ``--skip K`` (``--first 10 --skip 5``: problems 6 to 10), are run with
each planner, one run at a time, as separate processes (time limit ``S`` for the search,
4 GiB each):

* the toolkit's ``explicable plan --planner ff | opt | astar | lama`` (``lama``: not in the
  default list, it is the same search as ``fd-lama``);
* Fast Downward's own driver (its translator and search): ``fd-ehc`` = ``ehc(ff())`` with
  helpful actions, ``fd-lama`` = ``lama-first``, ``fd-lmcut`` = ``astar(lmcut())``;
* ``pyperplan`` (greedy best-first with h^FF; STRIPS only).

Every plan is checked with the toolkit's validator (``explicable.model.simulate``). A
*validator disagreement* is a plan of Fast Downward or pyperplan the validator rejects, or
a validated cost unlike the cost the planner reported; a *false unsolvable* is a planner
saying "unsolvable" where some planner found a valid plan. The report gives coverage per
domain and planner, these checks, ``opt``'s costs against ``fd-lmcut``'s, and the median
ratio of FF's search time to ``fd-ehc``'s on the problems both solve (all, and those where
Fast Downward's search needs at least 0.1 s); times are the planners' own search times
(grounding and translation excluded), measured in the same run. Fast Downward's is CPU
time (its timer reads ``CLOCK_PROCESS_CPUTIME_ID``); the toolkit's is wall time
(``search_s``) and, for ``ff``, also CPU time (``search_cpu_s``), and the report gives
FF's ratio both ways: on a shared machine only the CPU one compares like with like.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from explicable.errors import InputError
from explicable.model.ground import ground_files
from explicable.model.plan_io import parse_plan
from explicable.model.simulate import validate
from explicable.search.fast_downward import binary

#: STRIPS and ADL domains of the IPCs 1998-2011: derived predicates, quantified and
#: disjunctive conditions, conditional effects, action costs
DEFAULT_DOMAINS = (
    "airport-adl", "assembly", "blocks", "depot", "driverlog", "elevators-sat08-strips",
    "gripper", "logistics00", "miconic", "miconic-fulladl", "miconic-simpleadl",
    "openstacks-sat08-adl", "optical-telegraphs", "parcprinter-08-strips", "pathways",
    "philosophers", "psr-small", "rovers", "satellite", "schedule", "transport-sat08-strips",
    "trucks", "woodworking-sat08-strips", "zenotravel",
)
OURS = ("ff", "opt", "astar", "lama")
FD_CONFIGS = {
    "fd-ehc": ["--search", "let(h, ff(), ehc(h, preferred=[h]))"],
    "fd-lama": ["--alias", "lama-first"],
    "fd-lmcut": ["--search", "astar(lmcut())"],
}
PLANNERS = (*OURS, *FD_CONFIGS, "pyperplan")
DEFAULT_PLANNERS = ("ff", "opt", "astar", "fd-ehc", "fd-lama", "fd-lmcut", "pyperplan")
MEMORY_MB = 4096
EXE = str(Path(sys.executable).with_name("explicable"))
PYPERPLAN = str(Path(sys.executable).with_name("pyperplan"))


def problems(bench: Path, domain: str, first: int, skip: int = 0) -> list[tuple[Path, Path]]:
    """The first ``first`` (domain file, problem file) pairs of a domain folder, without the
    first ``skip`` of them."""
    folder = bench / domain
    if not folder.is_dir():
        raise InputError(f"no domain folder {domain!r}", bench)
    return problem_files(folder, skip, first)


def problem_files(folder: Path, skip: int = 0, first: int | None = None
                  ) -> list[tuple[Path, Path]]:
    """(domain file, problem file) pairs of a collection folder in natural order (problems
    ``skip + 1`` to ``first``); each problem's domain file found by the collection's
    naming (``domain_p01.pddl``, ``domain-p01.pddl``, ``p01-domain.pddl``, ``domain.pddl``)."""
    names = sorted((p for p in folder.glob("*.pddl") if "domain" not in p.name), key=_natural)
    out = []
    for p in names[skip:first]:
        prefix = p.stem.split("-")[0]
        for cand in (f"domain_{p.name}", f"domain-{p.name}", f"{prefix}-domain.pddl",
                     "domain.pddl"):
            if (folder / cand).exists():
                out.append((folder / cand, p))
                break
    return out


def _natural(path: Path) -> list:
    """``p2`` before ``p10``."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def _limit_memory() -> None:
    b = MEMORY_MB * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (b, b))


def _run(cmd: list[str], timeout: float, cwd: str | None = None
         ) -> tuple[int | None, str, str, float]:
    start = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd,
                              preexec_fn=_limit_memory)
    except subprocess.TimeoutExpired:
        return None, "", "", time.perf_counter() - start
    return proc.returncode, proc.stdout, proc.stderr, time.perf_counter() - start


def run_ours(planner: str, domain: Path, problem: Path, limit: float) -> dict:
    """``explicable plan``: verdict, plan, reported cost, search time."""
    code, out, err, wall = _run([EXE, "plan", str(domain), str(problem), "--planner", planner,
                                 "--json", "--time-limit", str(limit)], limit + 120)
    row: dict = {"wall_s": wall}
    if code == 0:
        data = json.loads(out)
        row.update(verdict="plan", plan=data["plan"], cost=data["cost"],
                   search_s=data["time_s"])
        if "cpu_s" in data:
            row["search_cpu_s"] = data["cpu_s"]
    elif code is None:
        row["verdict"] = "timeout"
    elif code == 1 and "unsolvable" in err:
        row["verdict"] = "unsolvable"
    elif code == 1:
        row["verdict"] = "limit"
    else:
        row.update(verdict="error", message=(err.strip().splitlines() or ["?"])[-1][:300])
    return row


def run_fd(config: str, domain: Path, problem: Path, limit: float) -> dict:
    """Fast Downward's own driver: translation and search."""
    driver = binary().parents[3] / "fast-downward.py"
    with tempfile.TemporaryDirectory(prefix="ipc-fd-") as tmp:
        plan_file = Path(tmp) / "sas_plan"
        opts = [sys.executable, str(driver), "--plan-file", str(plan_file),
                "--search-time-limit", f"{max(1, round(limit))}s",
                "--search-memory-limit", f"{MEMORY_MB}M"]
        files = [str(domain), str(problem)]
        config_args = FD_CONFIGS[config]
        # an alias is a driver option (before the files), a search configuration follows them
        cmd = opts + config_args + files if config_args[0] == "--alias" \
            else opts + files + config_args
        code, out, err, wall = _run(cmd, limit + 120, cwd=tmp)
        row: dict = {"wall_s": wall}
        m = re.search(r"Search time: ([\d.]+)s", out)
        if m:
            row["search_s"] = float(m.group(1))
        if plan_file.exists():
            text = plan_file.read_text()
            row["plan"] = [a for _, a in parse_plan(text)]
            m = re.search(r"; cost = (\d+)", text)
            row["cost"] = int(m.group(1)) if m else None
            row["verdict"] = "plan"
        elif code is None:
            row["verdict"] = "timeout"
        elif code in (10, 11):
            row["verdict"] = "unsolvable"
        elif code in (12, 22, 23, 24):
            row["verdict"] = "limit"  # 12: incomplete search failed (EHC); memory; time
        else:
            row.update(verdict="error", message=f"exit code {code}: "
                       + ((err or out).strip().splitlines() or ["?"])[-1][:200])
    return row


def run_pyperplan(domain: Path, problem: Path, limit: float) -> dict:
    """pyperplan's greedy best-first search with h^FF (it writes PROBLEM.soln)."""
    with tempfile.TemporaryDirectory(prefix="ipc-pyperplan-") as tmp:
        d, p = Path(tmp) / "domain.pddl", Path(tmp) / "problem.pddl"
        shutil.copyfile(domain, d)
        shutil.copyfile(problem, p)
        code, out, err, wall = _run([PYPERPLAN, "-H", "hff", "-s", "gbf", str(d), str(p)],
                                    limit, cwd=tmp)
        row: dict = {"wall_s": wall}
        m = re.search(r"Search time: ([\d.]+)", out + err)
        if m:
            row["search_s"] = float(m.group(1))
        soln = Path(str(p) + ".soln")
        if soln.exists():
            row["plan"] = [a for _, a in parse_plan(soln.read_text())]
            row["cost"] = None  # pyperplan plans are unit cost; validated below
            row["verdict"] = "plan"
        elif code is None:
            row["verdict"] = "timeout"
        elif "No solution" in out + err or "unsolvable" in (out + err).lower():
            row["verdict"] = "unsolvable"
        else:
            row.update(verdict="error", message=((err or out).strip().splitlines()
                                                 or ["?"])[-1][:200])
    return row


def run_one(planner: str, domain: Path, problem: Path, limit: float) -> dict:
    if planner in OURS:
        return run_ours(planner, domain, problem, limit)
    if planner in FD_CONFIGS:
        return run_fd(planner, domain, problem, limit)
    return run_pyperplan(domain, problem, limit)


def check(row: dict, domain: Path, problem: Path) -> None:
    """Validate the row's plan with the toolkit's validator (in place)."""
    if row.get("verdict") != "plan":
        return
    try:
        task = ground_files(domain, problem)
    except InputError as exc:
        row["valid"] = None
        row["validator"] = str(exc)
        return
    result = validate(task, row["plan"])
    row["valid"] = result.valid
    row["validated_cost"] = result.cost
    if not result.valid:
        row["validator"] = f"step {result.failed_step}: {result.reason}"
    row["length"] = len(row["plan"])
    del row["plan"]


def summarize(rows: list[dict], planners: list[str], domains: list[str]) -> str:
    by = {(r["domain"], r["problem"], r["planner"]): r for r in rows}
    keys = sorted({(r["domain"], r["problem"]) for r in rows})
    lines = []
    width = max(len(d) for d in domains) + 2
    head = "domain".ljust(width) + "  n " + " ".join(p.rjust(9) for p in planners)
    lines += [head, "-" * len(head)]
    totals = dict.fromkeys(planners, 0)
    n_total = 0
    for d in domains:
        ks = [k for k in keys if k[0] == d]
        n_total += len(ks)
        cells = []
        for p in planners:
            solved = sum(1 for k in ks if by.get((*k, p), {}).get("valid"))
            totals[p] += solved
            errors = sum(1 for k in ks if by.get((*k, p), {}).get("verdict") == "error")
            cells.append((f"{solved}" + (f"/{errors}e" if errors else "")).rjust(9))
        lines.append(d.ljust(width) + f"{len(ks):3d} " + " ".join(cells))
    lines.append("total".ljust(width) + f"{n_total:3d} "
                 + " ".join(str(totals[p]).rjust(9) for p in planners))
    lines.append("(solved with a valid plan; /Ne: N runs refused the input or failed)")
    lines.append("")
    # correctness
    solved_by_any = {k for k in keys if any(by.get((*k, p), {}).get("valid") for p in planners)}
    false_unsolvable = [(k, p) for k in solved_by_any for p in planners
                        if by.get((*k, p), {}).get("verdict") == "unsolvable"]
    ours = [p for p in planners if p in OURS]
    invalid_ours = [(k, p) for k in keys for p in ours if by.get((*k, p), {}).get("valid") is False]
    disagree = []
    for k in keys:
        for p in planners:
            r = by.get((*k, p))
            if not r or r.get("verdict") != "plan":
                continue
            if p not in OURS and r.get("valid") is False:
                disagree.append((k, p, r.get("validator")))
            elif r.get("valid") and r.get("cost") is not None \
                    and r["cost"] != r.get("validated_cost"):
                disagree.append((k, p, f"reported cost {r['cost']}, validated "
                                 f"{r.get('validated_cost')}"))
    lines.append(f"false 'unsolvable': {len(false_unsolvable)} "
                 + " ".join(f"{k[0]}/{k[1]}:{p}" for k, p in false_unsolvable))
    lines.append(f"invalid plans of the toolkit's planners: {len(invalid_ours)} "
                 + " ".join(f"{k[0]}/{k[1]}:{p}" for k, p in invalid_ours))
    lines.append(f"validator disagreements: {len(disagree)} "
                 + " ".join(f"{k[0]}/{k[1]}:{p} ({why})" for k, p, why in disagree))
    if "opt" in planners and "fd-lmcut" in planners:
        both = [k for k in keys if by.get((*k, "opt"), {}).get("valid")
                and by.get((*k, "fd-lmcut"), {}).get("valid")]
        differ = [k for k in both if by[(*k, "opt")]["validated_cost"]
                  != by[(*k, "fd-lmcut")]["validated_cost"]]
        lines.append(f"opt cost vs fd-lmcut: {len(both) - len(differ)} of {len(both)} "
                     "equal" + ("; differ: " + " ".join(f"{k[0]}/{k[1]}" for k in differ)
                                if differ else ""))
    for a, b in (("ff", "fd-lama"), ("ff", "fd-ehc")):
        if a in planners and b in planners:
            lines.append(f"coverage {a} {totals[a]} vs {b} {totals[b]} of {n_total}")
    # search times; opt (translation and Fast Downward's search) against Fast Downward's
    # whole run: wall times
    # (Fast Downward's "Search time" is CPU time: the CPU lines compare like with like on
    # a shared machine, where wall times grow with the load)
    for a, b, t, tb in (("ff", "fd-ehc", "search_s", "search_s"),
                        ("ff", "fd-ehc", "search_cpu_s", "search_s"),
                        ("ff", "fd-lama", "search_s", "search_s"),
                        ("opt", "fd-lmcut", "wall_s", "wall_s")):
        if a not in planners or b not in planners:
            continue
        common = [k for k in keys if by.get((*k, a), {}).get("valid")
                  and by.get((*k, b), {}).get("valid")
                  and by[(*k, a)].get(t) is not None and by[(*k, b)].get(tb) is not None]
        if t != tb and not common:
            continue   # rows from before the CPU times were recorded
        name = t if t == tb else f"{t} (FD: CPU {tb})"
        for floor in (0.0, 0.1):
            pairs = [(by[(*k, a)][t], by[(*k, b)][tb]) for k in common
                     if by[(*k, b)][tb] >= floor]
            if not pairs:
                lines.append(f"{name} {a} / {b} (FD >= {floor} s): no common problems")
                continue
            ratios = [x / max(y, 1e-4) for x, y in pairs]
            lines.append(f"{name} {a} / {b} (FD >= {floor} s): median ratio "
                         f"{statistics.median(ratios):.2f} over {len(pairs)} problems "
                         f"(median {statistics.median(x for x, _ in pairs):.3f} s vs "
                         f"{statistics.median(y for _, y in pairs):.3f} s)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bench", metavar="BENCH_DIR")
    ap.add_argument("--domains", default=",".join(DEFAULT_DOMAINS))
    ap.add_argument("--first", type=int, default=4, metavar="N")
    ap.add_argument("--skip", type=int, default=0, metavar="K",
                    help="leave out the first K of the first N problems (to run the rest)")
    ap.add_argument("--time-limit", type=float, default=20.0, metavar="S")
    ap.add_argument("--planners", default=",".join(DEFAULT_PLANNERS),
                    help="of " + ", ".join(PLANNERS))
    ap.add_argument("--out", metavar="RESULTS.jsonl", help="one JSON line per run")
    ap.add_argument("--summarize", metavar="RESULTS.jsonl", nargs="+",
                    help="print the report of earlier runs' --out files instead of running")
    args = ap.parse_args(argv)
    if args.summarize:
        rows = [json.loads(line) for f in args.summarize
                for line in Path(f).read_text().splitlines() if line.strip()]
        seen_d = list(dict.fromkeys(r["domain"] for r in rows))
        seen_p = list(dict.fromkeys(r["planner"] for r in rows))
        print(f"IPC benchmark (from {', '.join(args.summarize)}): "
              f"{len({(r['domain'], r['problem']) for r in rows})} problems")
        print(summarize(rows, [p for p in PLANNERS if p in seen_p], seen_d))
        return 0
    bench = Path(args.bench)
    domains = [d for d in args.domains.split(",") if d]
    planners = [p for p in args.planners.split(",") if p]
    unknown = [p for p in planners if p not in PLANNERS]
    if unknown or args.first <= 0 or args.time_limit <= 0 or not 0 <= args.skip < args.first:
        print(f"error: unknown planner(s) {unknown} or bad --first/--skip/--time-limit",
              file=sys.stderr)
        return 2
    try:
        work = [(d, dom, prob) for d in domains for dom, prob in problems(bench, d, args.first,
                                                                       args.skip)]
    except InputError as exc:
        print(exc, file=sys.stderr)
        return 2
    out = open(args.out, "w") if args.out else None  # noqa: SIM115 - appended per run
    rows: list[dict] = []
    start = time.perf_counter()
    for i, (d, dom, prob) in enumerate(work, 1):
        for p in planners:
            row = run_one(p, dom, prob, args.time_limit)
            check(row, dom, prob)
            row.update(domain=d, problem=prob.name, planner=p)
            rows.append(row)
            if out:
                out.write(json.dumps(row) + "\n")
                out.flush()
        done = [r for r in rows if r["problem"] == prob.name and r["domain"] == d]
        print(f"[{i}/{len(work)} {time.perf_counter() - start:.0f}s] {d}/{prob.name}: "
              + " ".join(f"{r['planner']}={r['verdict']}"
                         + ("" if r.get("valid", True) else "(INVALID)") for r in done),
              flush=True)
    if out:
        out.close()
    print()
    print(f"IPC benchmark: {len(work)} problems, {args.skip + 1} to {args.first} of "
          f"{len(domains)} "
          f"domains, {args.time_limit:g} s search limit, {MEMORY_MB} MiB; "
          f"{time.perf_counter() - start:.0f} s wall; {os.cpu_count()} CPUs")
    print(summarize(rows, planners, domains))
    return 0


if __name__ == "__main__":
    sys.exit(main())

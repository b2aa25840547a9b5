"""Compare two ``explicable reproduce`` output folders, times aside.

Usage: ``.venv/bin/python benchmarks/compare_results.py OLD NEW [--tol 0]``

Compares every value of ``results.json``, every cell of the CSV files (plans, θ, β, steps,
costs, p values, ...) and the saved models (``models/*.crfmodel``: the CRFsuite weights,
the chosen hyper-parameters, the cross-validation scores), except those whose key or
column names a time (contains ``time``) and the run's ``settings.jobs``. Prints one line per
difference and exits 1 if there is any (0 when the runs agree), 2 for a missing folder.
Numbers agree when ``|old - new| <= tol`` (default 0: identical).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

#: keys and columns that are not compared: wall/CPU times, and the worker count of the run
SKIPPED_KEYS = ("settings.jobs",)


def is_time(name: str) -> bool:
    """True for a key or column that holds a time (``time_s``, ``ff_time_s``, ...)."""
    return "time" in name.lower()


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _same(old: Any, new: Any, tol: float) -> bool:
    if isinstance(old, bool) or isinstance(new, bool):
        return old == new
    if isinstance(old, int | float) and isinstance(new, int | float):
        if math.isnan(old) and math.isnan(new):
            return True
        return abs(old - new) <= tol
    if isinstance(old, str) and isinstance(new, str):
        a, b = _number(old), _number(new)
        if a is not None and b is not None:
            return _same(a, b, tol)
    return old == new


def diff_values(old: Any, new: Any, where: str, tol: float) -> Iterator[str]:
    """The differences between two JSON values, as ``where: old -> new`` lines."""
    if where in SKIPPED_KEYS:
        return
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new), key=str):
            sub = f"{where}.{key}" if where else str(key)
            if is_time(str(key)):
                continue
            if key not in old:
                yield f"{sub}: only in NEW ({new[key]!r})"
            elif key not in new:
                yield f"{sub}: only in OLD ({old[key]!r})"
            else:
                yield from diff_values(old[key], new[key], sub, tol)
    elif isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            yield f"{where}: {len(old)} items -> {len(new)} items"
        for i, (a, b) in enumerate(zip(old, new, strict=False)):
            yield from diff_values(a, b, f"{where}[{i}]", tol)
    elif not _same(old, new, tol):
        yield f"{where}: {_short(old)} -> {_short(new)}"


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def read_json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))


def compare(old: Path, new: Path, tol: float = 0.0) -> list[str]:
    """All differences between the reproduce folders ``old`` and ``new``."""
    out: list[str] = []
    names = sorted({p.relative_to(old).as_posix() for p in old.rglob("*") if p.is_file()}
                   | {p.relative_to(new).as_posix() for p in new.rglob("*") if p.is_file()})
    for name in names:
        kind = Path(name).suffix
        if kind not in (".json", ".csv", ".crfmodel"):
            continue  # plots and the report are drawn from the values compared here
        a, b = old / name, new / name
        if not a.exists() or not b.exists():
            out.append(f"{name}: only in {'NEW' if b.exists() else 'OLD'}")
            continue
        if kind == ".csv":
            ra, rb = read_csv(a), read_csv(b)
            out += [f"{name}: {d}" for d in diff_values(ra, rb, "rows", tol)]
        else:
            out += [f"{name}: {d}" for d in diff_values(read_json(a), read_json(b), "", tol)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old", type=Path, help="the reference reproduce folder")
    ap.add_argument("new", type=Path, help="the reproduce folder to check")
    ap.add_argument("--tol", type=float, default=0.0,
                    help="absolute tolerance for numbers (default 0: identical)")
    args = ap.parse_args(argv)
    for folder in (args.old, args.new):
        if not (folder / "results.json").is_file():
            print(f"error: {folder}: no results.json (not a reproduce folder)", file=sys.stderr)
            return 2
    diffs = compare(args.old, args.new, args.tol)
    for d in diffs:
        print(d)
    checked = sum(1 for p in args.old.rglob("*") if p.suffix in (".json", ".csv", ".crfmodel"))
    if diffs:
        print(f"{len(diffs)} difference(s) in {checked} files (times aside)")
        return 1
    print(f"identical: {checked} files compared (times aside)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``explicable reproduce``: run the experiments and write results, report, plots and CSV.

The run is a loop over the experiments of :mod:`explicable.experiments.registry` (each one
:class:`~explicable.experiments.protocol.Experiment`) in two phases: first the long,
independent preparations the selected experiments need (E1, which trains its own models;
the shared rover model of E2-E5; the blocks model and test problems of E6;
:mod:`explicable.experiments.prepare`) as parallel tasks, then each experiment, whose
problems are the parallel tasks. Trained models are saved under ``DIR/models/`` and
shipped to the workers as bytes (:class:`~.common.ModelRef`).

Output (``DIR``): ``results.json`` (``interfaces.md`` schema; only the experiments run),
``report.md``, ``e1.png`` … ``e6.png``, and ``e*.csv`` (the results rows, plus one row per
problem / public goal / candidate plan).
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.experiments import registry
from explicable.experiments.common import ModelRef
from explicable.experiments.protocol import Context, Experiment, Section
from explicable.experiments.report import render
from explicable.experiments.runner import PRESETS, Executor, Settings
from explicable.experiments.schema import check_results
from explicable.fileio import atomic_write_bytes, atomic_write_text

#: every experiment name, in report order
EXPERIMENTS = registry.names()


def _prep(item: tuple[str, Settings], seed: int) -> tuple[Any, float]:
    name, settings = item
    t0 = time.perf_counter()
    return registry.preparations()[name](settings), time.perf_counter() - t0


def needs(exp: Experiment, names: tuple[str, ...], settings: Settings) -> tuple[str, ...]:
    """The preparations ``exp`` needs to run ``names`` at ``settings``: its optional
    ``needs_for(names, settings)`` (e.g. E1, which measures the shared rover model in the
    quick run), else its ``needs(names)``."""
    at = getattr(exp, "needs_for", None)
    return at(names, settings) if at is not None else exp.needs(names)


def selected(only: Iterable[str]) -> list[tuple[Experiment, tuple[str, ...]]]:
    """The experiments to run for the names ``only`` and the names each runs (with the
    names they imply, e.g. E5 -> E4), in report order."""
    asked = set(only)
    out = []
    for exp in registry.EXPERIMENTS:
        mine = {n for n in exp.names if n in asked}
        mine |= {exp.implies[n] for n in mine if n in exp.implies}
        if mine:
            out.append((exp, tuple(n for n in exp.names if n in mine)))
    return out


def csv_text(rows: Iterable[dict[str, Any]]) -> str:
    """``rows`` as CSV: the columns in first-seen order, empty cells for missing keys."""
    rows = list(rows)
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n", restval="")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    return buf.getvalue()


def run(settings: Settings, out: str | Path, only: Sequence[str] = EXPERIMENTS,
        log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the experiments ``only`` and write everything into ``out``; the results."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output folder: {exc.strerror}", out) from None
    note = log or (lambda msg: None)
    plan = selected(only)
    results: dict[str, Any] = {"settings": {"quick": settings.quick, "seed": settings.seed,
                                            "jobs": settings.jobs}}
    tables: dict[str, list[dict[str, Any]]] = {}
    preset = next((k for k, v in PRESETS.items() if v == settings.sizes), "custom")
    info: dict[str, Any] = {"preset": preset, "sizes": settings.sizes.to_json(), "wall_s": {},
                            "plots": {}, "experiments": {},
                            "ran": tuple(sorted(n for _, names in plan for n in names))}
    start = time.perf_counter()
    with Executor(settings) as ex:
        info["backend"] = ex.backend
        prepared = _prepare(ex, settings, plan, out, info["wall_s"], note)
        for exp, names in plan:
            note(f"{'/'.join(names)}: {exp.description}")
            t0 = time.perf_counter()
            o = exp.run(Context(settings, ex, {n: prepared[n] for n in needs(exp, names, settings)},
                                names))
            secs = time.perf_counter() - t0
            results.update(o.results)
            tables.update(o.tables)
            info["experiments"].update(o.info)
            for n in o.results:  # with the experiment's own preparations' time
                info["wall_s"][n] = info["wall_s"].get(n, 0.0) + secs
    errors = check_results(results, registry.schema())
    if errors:  # a bug, not a user's error: fail loudly
        raise RuntimeError("results do not match the schema: " + "; ".join(errors))
    note("writing plots, CSV files and the report")
    sections: list[Section] = []
    for exp, names in plan:
        info["plots"].update(exp.plots(results, info["experiments"], names, out))
        sections += exp.sections(results, info["experiments"], names)
    for name, rows in tables.items():
        atomic_write_text(out / f"{name}.csv", csv_text(rows))
    atomic_write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    info["total_s"] = time.perf_counter() - start
    atomic_write_text(out / "report.md", render(results, info, sections))
    return results


def _prepare(ex: Executor, settings: Settings, plan: list[tuple[Experiment, tuple[str, ...]]],
             out: Path, wall_s: dict[str, float], note: Callable[[str], None]
             ) -> dict[str, Any]:
    """The preparations the ``plan`` needs, run in parallel (their times into ``wall_s``);
    trained models are saved under ``out/models/``."""
    need = [n for n in registry.preparations()
            if any(n in needs(exp, names, settings) for exp, names in plan)]
    note("preparing in parallel: " + ", ".join(need))
    done = ex.map(_prep, [(n, settings) for n in need], "prep", "E1 and models")
    prepared = {}
    for name, (value, secs) in zip(need, done, strict=True):
        wall_s[name] = secs
        prepared[name] = value
        if isinstance(value, ModelRef):
            path = out / "models" / f"{name.split()[0]}.crfmodel"
            path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(path, value.data)
    return prepared

"""``explicable reproduce``: run E1-E6 and write results, report, plots and CSV files.

Models: E1 trains its own (``run_e1``, its sizes). E2-E5 share one rover model trained once
per run on ``model_train`` plans with 1..``model_max_hidden`` hidden goals (the paper's
1,900 with 1-3); E6 trains a blocks model on the blocks training set. Both are saved under
``DIR/models/`` and shipped to the workers as bytes (:class:`~.common.ModelRef`).

The run has two phases: first the independent, long preparation steps (:data:`PREP`: E1,
the two models, the blocks test problems) as parallel tasks, then E2, E3/E4 and E6, whose
problems are the parallel tasks.

Output (``DIR``): ``results.json`` (``interfaces.md`` schema; only the experiments run),
``report.md``, ``e1.png`` … ``e6.png``, and ``e*.csv`` (the results rows, plus one row per
problem / public goal / candidate plan).
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.experiments import plots
from explicable.experiments.common import ModelRef
from explicable.experiments.runner import PRESETS, Executor, Settings, task_seed
from explicable.experiments.schema import E1_KEYS, check_results
from explicable.fileio import atomic_write_bytes, atomic_write_text

EXPERIMENTS = ("E1", "E2", "E3", "E4", "E5", "E6")
#: the features of every model of the run
FEATURES = ("plan", "progress")


def parse_only(text: str | None) -> tuple[str, ...]:
    """``--only E1,E3`` -> ``("E1", "E3")`` (all when None); :class:`InputError` for an
    unknown name."""
    if not text:
        return EXPERIMENTS
    names = [t.strip().upper() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in EXPERIMENTS]
    if bad or not names:
        raise InputError(f"--only: unknown experiment(s) {', '.join(bad) or '(none)'}; "
                         f"choose from {', '.join(EXPERIMENTS)}")
    return tuple(n for n in EXPERIMENTS if n in names)


def train_model(records: Sequence[Any], seed: int, cv: bool = True) -> Any:
    """A :class:`explicable.crf.estimator.LabelModel` fitted on ``records`` the way E1 trains (with
    the state-free tail augmentation FF-EXPD's relaxed-plan suffixes need)."""
    from explicable.experiments.e1 import train_model as e1_train

    return e1_train(list(records), ",".join(FEATURES), seed, cv=cv)


def rover_model(settings: Settings) -> ModelRef:
    """The E2-E5 model: trained on ``model_train`` generated rover plans."""
    from explicable.datasets import rover as dataset

    sz = settings.sizes
    seed = task_seed(settings.seed, "rover-model", 0)
    records = dataset.generate(sz.model_train, max_hidden=sz.model_max_hidden, min_hidden=1,
                               seed=seed)
    return ModelRef.from_model(train_model(records, seed, sz.cv))


def blocks_model(settings: Settings) -> ModelRef:
    """The E6 model: trained on (an evenly spread subset of) the blocks training set."""
    from explicable.datasets import blocks as dataset

    sz = settings.sizes
    records = dataset.generate("train", settings.seed)
    if sz.blocks_train is not None and sz.blocks_train < len(records):
        # the records are the renamed copies of each base plan in turn, so an evenly spread
        # subset keeps every base plan once it is at least as large as their number
        step = len(records) / sz.blocks_train
        records = [records[int(i * step)] for i in range(sz.blocks_train)]
    return ModelRef.from_model(train_model(records, task_seed(settings.seed, "blocks-model", 0),
                                           sz.cv))


def blocks_problems(settings: Settings) -> list[Any]:
    """The blocks test problems of E6 (the first ``e6_problems`` of the 8)."""
    from explicable.datasets.blocks import test_problems

    probs = test_problems(settings.seed)
    n = settings.sizes.e6_problems
    return probs if n is None else probs[:n]


def e1_rows(settings: Settings) -> list[dict[str, Any]]:
    """E1's rows (:func:`explicable.experiments.e1.run_e1`, which trains its own models)."""
    from explicable.experiments.e1 import run_e1

    sz = settings.sizes
    kw = {} if sz.e1_ablation else {"ablation": ()}
    return run_e1(sz.e1_train, sz.e1_test, list(sz.ks), ",".join(FEATURES),
                  task_seed(settings.seed, "E1", 0), cv=sz.cv, **kw)


#: the independent preparation steps, longest first (so two workers balance well)
PREP = {"blocks problems": blocks_problems, "blocks model": blocks_model, "E1": e1_rows,
        "rover model": rover_model}


def _prep(item: tuple[str, Settings], seed: int) -> tuple[Any, float]:
    name, settings = item
    t0 = time.perf_counter()
    return PREP[name](settings), time.perf_counter() - t0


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
        log: Any = None) -> dict[str, Any]:
    """Run the experiments ``only`` and write everything into ``out``; the results."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output folder: {exc.strerror}", out) from None
    sz = settings.sizes
    ran = set(only)
    if "E5" in ran:
        ran.add("E4")  # E5 is the plan lengths of E4
    results: dict[str, Any] = {"settings": {"quick": settings.quick, "seed": settings.seed,
                                            "jobs": settings.jobs}}
    tables: dict[str, list[dict[str, Any]]] = {}
    preset = next((k for k, v in PRESETS.items() if v == sz), "custom")
    info: dict[str, Any] = {"preset": preset, "sizes": sz.to_json(), "wall_s": {},
                            "plots": {}, "weights": {}, "search": {}, "fallbacks": {},
                            "ran": tuple(sorted(ran))}
    start = time.perf_counter()

    def note(msg: str) -> None:
        if log is not None:
            log(msg)

    with Executor(settings) as ex:
        info["backend"] = ex.backend
        need = [n for n, want in (("blocks problems", "E6" in ran), ("blocks model", "E6" in ran),
                                  ("E1", "E1" in ran),
                                  ("rover model", bool(ran & {"E2", "E3", "E4"}))) if want]
        note("preparing in parallel: " + ", ".join(need))
        prep = dict(zip(need, ex.map(_prep, [(n, settings) for n in need], "prep",
                                     "E1 and models"), strict=True))
        for name, (_, secs) in prep.items():
            info["wall_s"]["E1" if name == "E1" else name] = secs
        for name in ("rover model", "blocks model"):
            if name in prep:
                path = out / "models" / f"{name.split()[0]}.crfmodel"
                path.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(path, prep[name][0].data)
        if "E1" in ran:
            rows = prep["E1"][0]
            results["E1"] = [{k: r.get(k) for k in E1_KEYS} for r in rows]
            tables["e1"] = [dict(r) for r in rows]
        if "rover model" in prep:
            ref = prep["rover model"][0]
            if "E2" in ran:
                from explicable.experiments import e2

                note("E2: selection")
                t0 = time.perf_counter()
                o = e2.run(ex, sz, ref)
                results["E2"] = o["rows"]
                tables.update(o["tables"])
                info["wall_s"]["E2"] = time.perf_counter() - t0
            variants = tuple(v for v in ("E3", "E4") if v in ran)
            if variants:
                from explicable.experiments import e3_e4

                note(f"{'/'.join(variants)}: synthesis")
                t0 = time.perf_counter()
                o = e3_e4.run(ex, sz, ref, variants)
                for v in variants:
                    results[v] = o["rows"][v]
                    tables[v.lower()] = o["rows"][v]
                    info["weights"][v] = o["weights"][v]
                    info["search"][v] = o["search"][v]
                    info["fallbacks"][v] = o["fallbacks"][v]
                tables["e3_e4_problems"] = o["problems"]
                secs = time.perf_counter() - t0
                for v in variants:
                    info["wall_s"][v] = secs
                if "E4" in variants and "E5" in ran:
                    tables["e5"] = [{k: r[k] for k in ("trial", "n", "ff_steps", "expd_steps")}
                                    for r in o["rows"]["E4"]]
        if "E6" in ran:
            from explicable.experiments import e6

            note("E6: OPT vs FF-EXPD")
            t0 = time.perf_counter()
            o = e6.run(ex, sz, prep["blocks model"][0], prep["blocks problems"][0])
            results["E6"] = o["summary"]
            tables["e6"] = [o["summary"]]
            tables["e6_problems"] = o["problems"]
            info["e6_problems"] = o["problems"]
            info["weights"]["E6"] = o["weights"]
            info["fallbacks"]["E6"] = o["fallbacks"]
            info["wall_s"]["E6"] = time.perf_counter() - t0

    errors = check_results(results)
    if errors:  # a bug, not a user's error: fail loudly
        raise RuntimeError("results do not match the schema: " + "; ".join(errors))
    note("writing plots, CSV files and the report")
    _plots(results, info, out)
    for name, rows in tables.items():
        atomic_write_text(out / f"{name}.csv", csv_text(rows))
    atomic_write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    info["total_s"] = time.perf_counter() - start
    from explicable.experiments.report import render

    atomic_write_text(out / "report.md", render(results, info))
    return results


def _plots(results: dict[str, Any], info: dict[str, Any], out: Path) -> None:
    p = info["plots"]
    if "E1" in results:
        plots.plot_e1(results["E1"], out / "e1.png")
        p["E1"] = "e1.png"
    if "E2" in results:
        plots.plot_e2(results["E2"], out / "e2.png")
        p["E2"] = "e2.png"
    if "E3" in results:
        plots.plot_trials(results["E3"], out / "e3.png", "E3: FF vs FF-EXPD (θ only)")
        p["E3"] = "e3.png"
    if "E4" in results:
        plots.plot_trials(results["E4"], out / "e4.png", "E4: FF vs FF-EXPD (β only)")
        p["E4"] = "e4.png"
        if "E5" in info["ran"]:
            plots.plot_e5(results["E4"], out / "e5.png")
            p["E5"] = "e5.png"
    if "E6" in results:
        plots.plot_e6(results["E6"], info.get("e6_problems", []), out / "e6.png")
        p["E6"] = "e6.png"

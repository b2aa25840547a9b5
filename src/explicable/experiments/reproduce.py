"""``explicable reproduce``: run E1-E6 and write results, report, plots and CSV files.

Models: E1 trains its own (``run_e1``, its sizes). E2-E5 share one rover model trained once
per run on ``model_train`` plans with 1..``model_max_hidden`` hidden goals (the paper's
1,900 with 1-3); E6 trains a blocks model on the blocks training set. Both are saved under
``DIR/models/`` and shipped to the workers as bytes (:class:`~.common.ModelRef`).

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
from explicable.fileio import atomic_write_text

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
    """A :class:`explicable.crf.LabelModel` fitted on ``records`` the way E1 trains (with
    the state-free tail augmentation FF-EXPD's relaxed-plan suffixes need)."""
    from explicable.experiments.e1 import train_model as e1_train

    return e1_train(list(records), ",".join(FEATURES), seed, cv=cv)


def rover_model(settings: Settings, out: Path) -> tuple[ModelRef, float]:
    """The E2-E5 model: trained on ``model_train`` generated rover plans, saved."""
    from explicable.domains.rover import dataset

    t0 = time.perf_counter()
    sz = settings.sizes
    seed = task_seed(settings.seed, "rover-model", 0)
    records = dataset.generate(sz.model_train, max_hidden=sz.model_max_hidden, min_hidden=1,
                               seed=seed)
    model = train_model(records, seed, sz.cv)
    path = out / "models" / "rover.crfmodel"
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    return ModelRef.from_model(model), time.perf_counter() - t0


def blocks_model(settings: Settings, out: Path) -> tuple[ModelRef, float]:
    """The E6 model: trained on the blocks training set of spec 3.3, saved."""
    from explicable.domains.blocks import dataset

    t0 = time.perf_counter()
    sz = settings.sizes
    records = dataset.generate("train", settings.seed)
    if sz.blocks_train is not None and sz.blocks_train < len(records):
        # an evenly spread subset: the records are renamed copies of each base plan in turn
        step = len(records) / sz.blocks_train
        records = [records[int(i * step)] for i in range(sz.blocks_train)]
    model = train_model(records, task_seed(settings.seed, "blocks-model", 0), sz.cv)
    path = out / "models" / "blocks.crfmodel"
    path.parent.mkdir(parents=True, exist_ok=True)
    model.save(path)
    return ModelRef.from_model(model), time.perf_counter() - t0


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
    info: dict[str, Any] = {"preset": preset, "sizes": sz.to_json(), "wall_s": {}, "plots": {}, "weights": {},
                            "fallbacks": {}, "ran": tuple(sorted(ran))}
    start = time.perf_counter()

    def note(msg: str) -> None:
        if log is not None:
            log(msg)

    with Executor(settings) as ex:
        info["backend"] = ex.backend
        if "E1" in ran:
            from explicable.experiments.e1 import run_e1

            note("E1: training and testing the rover model")
            t0 = time.perf_counter()
            kw = {} if sz.e1_ablation else {"ablation": ()}
            rows = run_e1(sz.e1_train, sz.e1_test, list(sz.ks), ",".join(FEATURES),
                          task_seed(settings.seed, "E1", 0), cv=sz.cv, **kw)
            results["E1"] = [{k: r.get(k) for k in E1_KEYS} for r in rows]
            tables["e1"] = [dict(r) for r in rows]
            info["wall_s"]["E1"] = time.perf_counter() - t0
        if ran & {"E2", "E3", "E4"}:
            note(f"training the rover model on {sz.model_train} plans")
            ref, secs = rover_model(settings, out)
            info["wall_s"]["model"] = secs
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

            note("E6: training the blocks model")
            t0 = time.perf_counter()
            ref6, secs = blocks_model(settings, out)
            info["wall_s"]["blocks model"] = secs
            note("E6: OPT vs FF-EXPD")
            o = e6.run(ex, sz, ref6, settings.seed)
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

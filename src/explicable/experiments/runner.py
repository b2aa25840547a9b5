"""Run settings, per-task seeds, progress bars and the parallel map of the experiments.

* :class:`Sizes` holds how much each experiment does; :data:`FULL` is the paper's settings
  (spec section 7), :data:`QUICK` the ``--quick`` run (the README gives its time) and
  :data:`TINY` a smoke run for tests. :func:`sizes_from` reads an override (a preset name or
  a JSON object of fields), from ``--sizes`` or the ``EXPLICABLE_REPRODUCE_SIZES``
  environment variable.
* :func:`task_seed` derives each task's seed from the run's seed, a stream name and the
  task's index, so results do not depend on how tasks are spread over workers.
* :class:`Executor` maps a function over tasks serially, with joblib's process pool
  (``--jobs N``), or on a Dask cluster through joblib's ``dask`` backend (``--dask ADDRESS``
  or ``--dask local``); results always come back in input order.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import zlib
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from explicable.errors import InputError

T = TypeVar("T")
R = TypeVar("R")

#: the environment variable that overrides the sizes (a preset name or a JSON object)
SIZES_ENV = "EXPLICABLE_REPRODUCE_SIZES"


@dataclass(frozen=True)
class Sizes:
    """How much each experiment does (defaults: the paper's settings, spec section 7)."""

    #: E1: training plans (1..e1_train_max_hidden hidden goals), test plans per k
    e1_train: int = 1000
    e1_test: int = 100
    e1_train_max_hidden: int = 3
    #: E1: also train the feature ablation (plan only; plan + relaxed progress)
    e1_ablation: bool = True
    #: E1: measure the rover model of E2-E5 instead of training a model of its own, when
    #: that one is trained the same way (as many plans, 1-3 hidden goals; the quick run)
    e1_shared_model: bool = False
    #: the maximum numbers of hidden goals of E1 and E2
    ks: tuple[int, ...] = (1, 2, 3, 4, 5, 6)
    #: choose the CRF's L1/L2 by cross-validation (False: the defaults) for every model
    cv: bool = True
    #: the rover model of E2-E5: training plans and their maximum number of hidden goals
    model_train: int = 1900
    model_max_hidden: int = 3
    #: E2: public goals per k and candidate problems (different G') per public goal
    e2_goals: int = 50
    e2_candidates: int = 20
    #: E3/E4/E5: trials, problems per trial, maximum hidden goals, the keep threshold on
    #: FF's predicted θ, random optimal plans for the oracle
    e3_trials: int = 6
    e3_problems: int = 100
    e3_max_hidden: int = 6
    e3_keep_below: float = 0.85
    oracle_plans: int = 20
    #: E3/E4's oracle ladder and top-k + EXPD-SELECT (K*, one call per kept problem): the
    #: quality bound (plans of cost <= kstar_quality x optimal), K*'s cap on plans (the
    #: all-optimal rung is complete below it), the cheapest plans the kstar_quality rung and
    #: top-k + EXPD-SELECT use, and K*'s search time limit in seconds (the driver gets slack)
    kstar_quality: float = 1.25
    kstar_max_plans: int = 1000
    kstar_candidates: int = 200
    kstar_time_limit: float = 20.0
    #: limits per FF-EXPD call: expansions (deterministic, so the default) and seconds
    #: (a safety net; a run that hits it is no longer reproducible to the bit)
    expd_node_limit: int | None = 20_000
    expd_time_limit: float | None = None
    #: E6: blocks training records, an evenly spread subset of the ~15,000 renamed copies
    #: (None = all, the paper's setting; about 1.5 minutes to train), and how many of the 8
    #: test problems (None = all)
    blocks_train: int | None = None
    e6_problems: int | None = None
    #: E7 (the new domains), per domain: training plans (1-3 hidden errands),
    #: test plans per k, the ks, synthesis problems (1..max(e7_ks) hidden errands), the
    #: most optimal plans labelled for the all-optimal oracle, the node limit of the
    #: search for them
    e7_train: int = 300
    #: E7: choose the CRF's L1/L2 by cross-validation (and ``cv``)
    e7_cv: bool = True
    e7_test: int = 50
    e7_ks: tuple[int, ...] = (1, 2, 3, 4)
    e7_problems: int = 60
    e7_all_cap: int = 500
    e7_oracle_nodes: int = 100_000
    #: E7's 1.25x rung and top-k + EXPD-SELECT (K*, plans of cost <= kstar_quality x
    #: optimal, one call per problem): K*'s cap on plans, its search time limit (seconds),
    #: the cheapest plans labelled as candidates
    e7_kstar_max_plans: int = 300
    e7_kstar_time_limit: float = 5.0
    e7_kstar_candidates: int = 100
    #: E7: also train the ablation without exact tables (``plan,progress.relaxed``)
    e7_ablation: bool = True
    #: E8: E3-like rover problems whose optimal plans are explained (1..e8_max_hidden
    #: hidden goals), and E3-like scenarios drawn for the obfuscation (kept as in E3)
    e8_rover: int = 20
    e8_max_hidden: int = 4
    e8_obfuscate: int = 100
    #: E9 (other observers): the observers, training sizes, annotators a plan (noisy
    #: observers and populations; deterministic ones get 1), test plans, the feature
    #: configuration and whether the model's search runs (``features="auto"`` needs it to
    #: choose), scenarios judged in planning and candidates per scenario
    e9_observers: tuple[str, ...] = ("spec", "line", "greedy", "priority", "forgiving",
                                     "boltzmann", "coarse", "population")
    e9_sizes: tuple[int, ...] = (25, 50, 100, 200, 400, 800)
    e9_annotators: tuple[int, ...] = (1, 3, 5)
    e9_test: int = 100
    e9_features: str = "auto"
    e9_cv: bool = True
    e9_problems: int = 20
    e9_candidates: int = 8

    def to_json(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["ks"] = list(self.ks)
        d["e7_ks"] = list(self.e7_ks)
        for key in ("e9_observers", "e9_sizes", "e9_annotators"):
            d[key] = list(getattr(self, key))
        return d


FULL = Sizes()
QUICK = Sizes(e1_train=300, e1_test=30, e1_ablation=False, e1_shared_model=True,
              model_train=300, e2_goals=10,
              e2_candidates=10, e3_trials=2, e3_problems=20, oracle_plans=10,
              kstar_candidates=100, blocks_train=500, e7_train=100, e7_cv=False, e7_test=12,
              e7_ks=(1, 2, 3), e7_problems=20, e7_all_cap=200, e7_oracle_nodes=30_000,
              e7_kstar_max_plans=200, e7_kstar_candidates=50, e7_ablation=False, e8_rover=3,
              e8_max_hidden=3, e8_obfuscate=20, e9_observers=("line", "population"),
              e9_sizes=(25, 50), e9_annotators=(1, 3), e9_test=20,
              e9_features="plan,progress,geometry,progress.groups,history", e9_cv=False,
              e9_problems=2, e9_candidates=4)
TINY = Sizes(e1_train=30, e1_test=4, e1_ablation=False, ks=(1, 3), cv=False, model_train=30,
             e2_goals=3, e2_candidates=3, e3_trials=1, e3_problems=4, e3_keep_below=1.01,
             oracle_plans=3, kstar_max_plans=300, kstar_candidates=20, expd_node_limit=5_000,
             blocks_train=30, e6_problems=2, e7_train=12, e7_test=3, e7_ks=(1, 2),
             e7_problems=2, e7_all_cap=20, e7_oracle_nodes=20_000, e7_kstar_max_plans=50,
             e7_kstar_candidates=10, e7_ablation=False, e8_rover=1,
             e8_max_hidden=2, e8_obfuscate=4, e9_observers=("line", "population"),
             e9_sizes=(10,), e9_annotators=(1, 2), e9_test=6, e9_cv=False,
             e9_features="plan,progress,geometry,progress.groups,history", e9_problems=1,
             e9_candidates=3)
PRESETS = {"full": FULL, "quick": QUICK, "tiny": TINY}


def sizes_from(spec: str | None, quick: bool) -> Sizes:
    """The sizes of a run: the preset of ``--quick`` (or the full run), changed by ``spec``:
    a preset name (``full``, ``quick``, ``tiny``) or a JSON object of :class:`Sizes` fields
    (applied on top of the preset)."""
    base = QUICK if quick else FULL
    if not spec:
        return base
    spec = spec.strip()
    if spec in PRESETS:
        return PRESETS[spec]
    try:
        obj = json.loads(spec)
    except json.JSONDecodeError as exc:
        raise InputError(f"sizes must be one of {', '.join(PRESETS)} or a JSON object: {exc}",
                         SIZES_ENV) from None
    if not isinstance(obj, dict):
        raise InputError("sizes must be a JSON object of fields", SIZES_ENV)
    if "preset" in obj:
        name = obj.pop("preset")
        if name not in PRESETS:
            raise InputError(f"unknown sizes preset {name!r}", SIZES_ENV)
        base = PRESETS[name]
    names = {f.name for f in dataclasses.fields(Sizes)}
    unknown = sorted(set(obj) - names)
    if unknown:
        raise InputError(f"unknown size field(s): {', '.join(unknown)}", SIZES_ENV)
    for key in ("ks", "e7_ks", "e9_sizes", "e9_annotators"):
        if key in obj:
            obj[key] = tuple(int(k) for k in obj[key])
    if "e9_observers" in obj:
        obj["e9_observers"] = tuple(str(k) for k in obj["e9_observers"])
    return dataclasses.replace(base, **obj)


@dataclass(frozen=True)
class Settings:
    """One run of ``explicable reproduce``."""

    quick: bool = False
    seed: int = 0
    jobs: int = 1
    #: None: joblib's local processes; ``"local"``: a local Dask cluster; else a scheduler
    dask: str | None = None
    quiet: bool = False
    sizes: Sizes = field(default_factory=Sizes)


def task_seed(seed: int, stream: str, index: int) -> int:
    """A 32-bit seed for task ``index`` of ``stream`` in a run with ``seed``
    (``numpy.random.SeedSequence`` over the three; independent of the worker layout)."""
    ss = np.random.SeedSequence([int(seed) & 0xFFFFFFFF, zlib.crc32(stream.encode()), index])
    return int(ss.generate_state(1)[0])


def progress_enabled(quiet: bool) -> bool:
    """Progress bars only on a terminal and without ``--quiet``."""
    return not quiet and sys.stderr.isatty()


def progress(items: Sequence[T] | Iterator[T], total: int | None, desc: str,
             enabled: bool) -> Iterator[T]:
    """``items`` wrapped in a tqdm bar (on stderr) when ``enabled``."""
    if not enabled:
        yield from items
        return
    from tqdm import tqdm

    yield from tqdm(items, total=total, desc=desc, leave=False, dynamic_ncols=True,
                    file=sys.stderr)


def _call(fn: Callable[..., R], item: Any, seed: int) -> R:
    return fn(item, seed)


class Executor:
    """Maps tasks serially, on joblib's process pool or on a Dask cluster.

    Use as a context manager: a Dask client (and, for ``"local"``, a
    ``distributed.LocalCluster``) lives as long as the ``with`` block.
    """

    def __init__(self, settings: Settings):
        self.settings = settings
        self.jobs = max(1, int(settings.jobs))
        self.enabled = progress_enabled(settings.quiet)
        self._stack = ExitStack()
        self._client = None

    def __enter__(self) -> Executor:
        addr = self.settings.dask
        if addr:
            try:
                from distributed import Client, LocalCluster
            except ImportError:  # pragma: no cover - the extra is missing
                raise InputError("--dask needs the 'dask' extra: "
                                 "pip install 'explicable[dask]'") from None
            if addr == "local":
                cluster = self._stack.enter_context(LocalCluster(
                    n_workers=self.jobs, threads_per_worker=1, processes=True,
                    dashboard_address=None))
                self._client = self._stack.enter_context(Client(cluster))
            else:
                try:
                    self._client = self._stack.enter_context(Client(addr, timeout=30))
                except OSError as exc:
                    raise InputError(f"cannot reach the Dask scheduler: {exc}", addr) from None
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    @property
    def backend(self) -> str:
        """``serial``, ``loky`` or ``dask``."""
        if self._client is not None:
            return "dask"
        return "loky" if self.jobs > 1 else "serial"

    def map(self, fn: Callable[[T, int], R], items: Sequence[T], stream: str,
            desc: str | None = None) -> list[R]:
        """``[fn(item, seed_i) for i, item in enumerate(items)]`` with
        ``seed_i = task_seed(run seed, stream, i)``, in input order, possibly in parallel.
        ``fn`` must be picklable (a module-level function or a ``functools.partial`` of one)
        for the parallel backends."""
        seeds = [task_seed(self.settings.seed, stream, i) for i in range(len(items))]
        desc = desc or stream
        if self.backend == "serial" or len(items) <= 1:
            it = (fn(item, s) for item, s in zip(items, seeds, strict=True))
            return list(progress(it, len(items), desc, self.enabled))
        from joblib import Parallel, delayed, parallel_config

        calls = [delayed(_call)(fn, item, s) for item, s in zip(items, seeds, strict=True)]
        if self.backend == "dask":
            with parallel_config(backend="dask", n_jobs=-1):
                out = Parallel(return_as="generator")(calls)
                return list(progress(out, len(items), desc, self.enabled))
        par = Parallel(n_jobs=self.jobs, return_as="generator", batch_size=1)
        return list(progress(par(calls), len(items), desc, self.enabled))


def env_sizes() -> str | None:
    """The sizes override from the environment, if any."""
    return os.environ.get(SIZES_ENV) or None

"""`explicable reproduce`: run the experiments (spec section 7 and this project's own; the
registry, :mod:`explicable.experiments.registry`, names them).

Writes ``DIR/results.json`` (the schema of ``interfaces.md``), ``DIR/report.md`` (our
numbers beside the paper's, the tests, the plots), one PNG per figure and CSV files.
``--jobs N`` solves problems on N processes (joblib); ``--dask ADDRESS`` runs the same
tasks on a Dask cluster through joblib's dask backend (``--dask local`` starts a local
cluster of ``--jobs`` worker processes). Results do not depend on ``--jobs`` or the
backend: each task's seed is derived from ``--seed`` and its index.

On a cluster (every worker needs this package installed, e.g. pip install
'explicable[dask]'; trained models travel with the tasks, no shared disk is needed):

    dask scheduler                                   # on the scheduler host
    dask worker tcp://HOST:8786 --nthreads 1 --nworkers 8   # on each worker host
    explicable reproduce --dask tcp://HOST:8786 --out results
"""

from __future__ import annotations

import argparse
import os
import sys

from explicable.errors import InputError
from explicable.wording import plain

#: stands in the help texts for the experiments' names, filled in from the registry when
#: the help is shown (importing the experiments costs seconds: ``explicable --help`` and the
#: other commands do not pay for it)
EXPERIMENTS = "%(experiments)s"


def experiment_names() -> str:
    """The registry's experiment names, e.g. ``E1-E8`` when they run E1 to E8 in order,
    else listed with commas."""
    from explicable.experiments import registry

    names = registry.names()
    numbers = [int(n[1:]) if n[:1] == "E" and n[1:].isdigit() else None for n in names]
    if len(names) > 2 and None not in numbers \
            and numbers == list(range(numbers[0], numbers[0] + len(numbers))):
        return f"{names[0]}-{names[-1]}"
    return ", ".join(names)


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """The help of ``reproduce``: :data:`EXPERIMENTS` replaced by the registry's names."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return super()._fill_text(text.replace(EXPERIMENTS, experiment_names()), width,
                                  indent)

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = super()._get_help_string(action)
        return None if text is None else text.replace(EXPERIMENTS, experiment_names())


def default_jobs() -> int:
    """The cores this process may run on (``os.sched_getaffinity``, else
    ``os.cpu_count``): the default ``--jobs``."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce", help="run the experiments; results, report, plots, CSV",
        description=f"Run the experiments {EXPERIMENTS}.\n\n" + plain(__doc__.split("\n\n", 1)[1]),
        formatter_class=_Formatter)
    p.add_argument("--quick", action="store_true",
                   help="smaller sizes instead of the paper's")
    p.add_argument("--out", default="reproduce-out", metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="parallel worker processes (default: the machine's cores, "
                        f"here {default_jobs()})")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default: 0)")
    p.add_argument("--only", metavar="E1,E3,...",
                   help=f"run only these experiments (of {EXPERIMENTS}; E5 needs E4 and "
                        "runs it)")
    p.add_argument("--dask", metavar="ADDRESS|local",
                   help="run tasks on a Dask cluster: a scheduler address such as "
                        "tcp://host:8786, or 'local' for a local cluster of --jobs processes "
                        "(needs the 'dask' extra)")
    p.add_argument("--quiet", action="store_true", help="no progress bars or messages")
    # for tests and experiments: a sizes preset (full, quick, tiny) or a JSON object of
    # fields; also read from $EXPLICABLE_REPRODUCE_SIZES
    p.add_argument("--sizes", help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from explicable.experiments import registry, reproduce
    from explicable.experiments.runner import Settings, env_sizes, sizes_from

    if args.jobs is None:
        args.jobs = default_jobs()
    if args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {args.jobs}")
    only = registry.parse_only(args.only)
    sizes = sizes_from(args.sizes or env_sizes(), args.quick)
    settings = Settings(quick=args.quick, seed=args.seed, jobs=args.jobs, dask=args.dask,
                        quiet=args.quiet, sizes=sizes)
    log = None if args.quiet else (lambda m: print(f"reproduce: {m}", file=sys.stderr))
    reproduce.run(settings, args.out, only, log=log)
    if not args.quiet:
        print(f"reproduce: wrote {args.out}/results.json and {args.out}/report.md",
              file=sys.stderr)
    return 0

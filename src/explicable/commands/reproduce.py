"""`explicable reproduce`: run the paper's experiments E1-E6 (spec section 7).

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
import sys

from explicable.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce", help="run the paper's experiments E1-E6; results, report, plots, CSV",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="smaller sizes (under 3 minutes on 2 cores) instead of the paper's")
    p.add_argument("--out", default="reproduce-out", metavar="DIR",
                   help="output folder (default: %(default)s)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="parallel worker processes (default: 1)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default: 0)")
    p.add_argument("--only", metavar="E1,E3,...",
                   help="run only these experiments (E1..E7; E5 needs E4 and runs it)")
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

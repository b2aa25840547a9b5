"""`explicable generate rover|blocks|household|warehouse|building`: simulated, labelled
datasets of the built-in domains."""

from __future__ import annotations

import argparse
import importlib

from explicable.commands.argtypes import whole_number
from explicable.console import busy, progress
from explicable.domains.rover.scenario import MAX_CELLS
from explicable.errors import InputError
from explicable.labels.records import Record, write_dataset


def _grid(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() and int(p) > 0 for p in parts):
        raise argparse.ArgumentTypeError(f"expected WxH like 4x4, not {text!r}")
    w, h = int(parts[0]), int(parts[1])
    if w * h > MAX_CELLS:
        raise argparse.ArgumentTypeError(f"a grid of at most {MAX_CELLS} cells, not {text}")
    return w, h


_count = whole_number(0, "must be >= 0")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="simulated labelled datasets (rover, blocks, E7's domains)",
                       description="Generate scenarios, plans and ground-truth labels of a "
                                   "built-in domain as a JSON Lines dataset.")
    dom = p.add_subparsers(dest="domain", metavar="DOMAIN", parser_class=type(p))
    dom.required = True

    r = dom.add_parser("rover", help="rover scenarios, plans for G', simulated-human labels",
                       description="Random rover scenarios (spec 3.1), a plan for the agent "
                                   "goal G' each, labelled by the simulated human (spec 3.2).")
    r.add_argument("--count", type=_count, required=True, metavar="N", help="number of plans")
    r.add_argument("--max-hidden", type=_count, default=3, metavar="K",
                   help="most hidden goals per scenario (default 3)")
    r.add_argument("--min-hidden", type=_count, default=1, metavar="K",
                   help="fewest hidden goals per scenario (default 1)")
    r.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    r.add_argument("--grid", type=_grid, default=(4, 4), metavar="WxH",
                   help="grid size (default 4x4)")
    r.add_argument("--planner", choices=("ff", "optimal"), default="ff",
                   help="ff: the project's FF (default); optimal: a uniformly random "
                        "optimal plan")
    r.add_argument("--out", required=True, metavar="DATA", help="output dataset (.jsonl)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=run_rover)

    b = dom.add_parser("blocks", help="the heavy-blocks training or test set (spec 3.3)",
                       description="The blocks-world problem set with labelled plans.")
    b.add_argument("--split", choices=("train", "test"), required=True,
                   help="the training problems or the test problems")
    b.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    b.add_argument("--out", required=True, metavar="DATA", help="output dataset (.jsonl)")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=run_blocks)

    for name, what in (("household", "a household robot delivering items, wiping rooms"),
                       ("warehouse", "two carriers shipping and stowing packages"),
                       ("building", "a courier robot; stairs cost it 5, the human 1")):
        e = dom.add_parser(name, help=f"E7: {what}",
                           description=f"Random {name} scenarios (E7: {what}), FF's plan for "
                                       "the agent's goal after 0-2 random actions, labelled "
                                       "by the model-based human (one task per goal "
                                       "predicate).")
        e.add_argument("--count", type=_count, required=True, metavar="N",
                       help="number of plans")
        e.add_argument("--max-hidden", type=_count, default=3, metavar="K",
                       help="most hidden errands per scenario (default 3)")
        e.add_argument("--min-hidden", type=_count, default=1, metavar="K",
                       help="fewest hidden errands per scenario (default 1)")
        e.add_argument("--seed", type=int, default=0, metavar="S",
                       help="random seed (default 0)")
        e.add_argument("--out", required=True, metavar="DATA", help="output dataset (.jsonl)")
        e.add_argument("--quiet", action="store_true", help="no progress bar")
        e.set_defaults(func=run_errands)


def run_rover(args: argparse.Namespace) -> int:
    from explicable.datasets.rover import iter_records

    if args.min_hidden > args.max_hidden:
        raise InputError(f"--min-hidden {args.min_hidden} is more than "
                         f"--max-hidden {args.max_hidden}")
    records = iter_records(args.count, args.max_hidden, args.min_hidden, args.seed,
                           args.grid, args.planner)
    out = list(progress(records, args.count, "rover plans", args.quiet, unit="plan"))
    write_dataset(args.out, out)
    return 0


def run_errands(args: argparse.Namespace) -> int:
    from explicable.datasets.errands import generate_record

    if args.min_hidden > args.max_hidden:
        raise InputError(f"--min-hidden {args.min_hidden} is more than "
                         f"--max-hidden {args.max_hidden}")
    records = (generate_record(args.domain, i, args.max_hidden, args.min_hidden, args.seed)
               for i in range(args.count))
    write_dataset(args.out, list(progress(records, args.count, f"{args.domain} plans",
                                          args.quiet)))
    return 0


def run_blocks(args: argparse.Namespace) -> int:
    try:
        module = importlib.import_module("explicable.datasets.blocks")
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.startswith("explicable"):
            raise InputError("the blocks-world dataset generator is not available "
                             "(explicable.datasets.blocks is missing)") from None
        raise
    generate = getattr(module, "generate", None)
    if generate is None:
        raise InputError("the blocks-world dataset generator is not available "
                         "(explicable.datasets.blocks has no generate())")
    with busy(f"blocks {args.split} set", args.quiet):
        records: list[Record] = list(generate(args.split, args.seed))
    write_dataset(args.out, records)
    return 0

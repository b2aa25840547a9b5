"""`explicable render DATA [--index I] --out FILE.png|.svg`: draw one labelled plan."""

from __future__ import annotations

import argparse
import importlib
import inspect
from pathlib import Path

from explicable.domains import BUILTIN
from explicable.errors import InputError
from explicable.fileio import refuse_input_as_output
from explicable.labels.records import iter_dataset_lines


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="draw a labelled plan (rover grid, block stacks, or "
                                      "any domain's plan as a timeline)",
                       description="Draw record I of a dataset, with the label pair of each "
                                   "step, as a PNG or SVG picture: the states of a built-in "
                                   "domain, or a timeline of the actions with their labels "
                                   "for any other domain (and with --timeline).")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines)")
    p.add_argument("--index", type=int, default=0, metavar="I",
                   help="which record, counting from 0 (default 0)")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="the picture: FILE.png or FILE.svg")
    p.add_argument("--timeline", action="store_true",
                   help="a timeline of the actions with their labels (what any other "
                        "domain's plan is drawn as) instead of the built-in domain's states")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".svg"):
        raise InputError("the picture must be a .png or .svg file", out)
    if args.index < 0:
        raise InputError(f"--index must be >= 0, not {args.index}")
    refuse_input_as_output(out, args.data)
    record = None
    count = line = 0
    for i, (number, r) in enumerate(iter_dataset_lines(args.data)):
        count += 1
        if i == args.index:
            record, line = r, number
            break
    if record is None:
        raise InputError(f"no record {args.index} (the dataset has {count})", args.data)
    if args.timeline or record.domain not in BUILTIN:
        from explicable.domains import timeline

        draw = timeline.draw
    else:
        try:
            module = importlib.import_module(f"explicable.domains.{record.domain}.render")
            draw = module.draw
        except ModuleNotFoundError as exc:
            if not (exc.name and exc.name.startswith("explicable")):
                raise
            from explicable.domains import timeline

            draw = timeline.draw
    try:
        if "index" in inspect.signature(draw).parameters:
            draw(record, out, index=args.index)
        else:
            draw(record, out)
    except InputError as exc:
        if exc.where == str(out):  # the picture file's own error
            raise
        # the drawings name the record as its id or not at all
        raise exc.of_record(record.id, (None, record.id, f"record {record.id}"), args.data,
                            line) from None
    return 0

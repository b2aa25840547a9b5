"""`explicable measure DATA [--json]`: θ and β of each record's own labels."""

from __future__ import annotations

import argparse
import json
import sys

from explicable.errors import InputError
from explicable.labels.measures import beta, theta
from explicable.labels.records import iter_dataset_lines
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("measure", help="explicability θ and predictability β of labelled plans",
                       description="Print θ and β of each record's labels, in input order.")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines) with labelled plans")
    p.add_argument("--json", action="store_true",
                   help='one JSON object per record: {"id", "theta", "beta"}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = sys.stdout
    rows = []
    for record in _labelled(args.data):
        t, b = theta(record.labels), beta(record.labels)
        if args.json:
            out.write(json.dumps({"id": record.id, "theta": t, "beta": b}) + "\n")
        else:
            rows.append((record.id, t, b))
    if not args.json:
        width = max([len("id")] + [len(r[0]) for r in rows])
        out.write(f"{'id':<{width}}  theta   beta\n")
        for rid, t, b in rows:
            out.write(f"{rid:<{width}}  {t:.4f}  {b:.4f}\n")
        if rows:
            mt = sum(r[1] for r in rows) / len(rows)
            mb = sum(r[2] for r in rows) / len(rows)
            out.write(f"{'mean':<{width}}  {mt:.4f}  {mb:.4f}   ({plural(len(rows), 'plan')})\n")
    return 0


def _labelled(path: str):
    """The records of ``path``; a record without labels is an error naming its line."""
    for line, record in iter_dataset_lines(path):
        if record.labels is None:
            raise InputError(f"record {record.id!r} has no labels", path, line)
        yield record

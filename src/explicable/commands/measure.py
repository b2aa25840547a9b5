"""`explicable measure` (not yet implemented)."""

from __future__ import annotations

import argparse

from explicable.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("measure", help="(not yet implemented)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    raise InputError("'measure' is not implemented yet")

"""`explicable validate` (not yet implemented)."""

from __future__ import annotations

import argparse

from explicable.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="(not yet implemented)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    raise InputError("'validate' is not implemented yet")

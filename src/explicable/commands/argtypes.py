"""Argument types shared by the sub-commands: argparse turns their errors into one
usage line and exit code 2."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def whole_number(minimum: int, message: str) -> Callable[[str], int]:
    """An argparse type for an integer ``>= minimum``; ``message`` says the bound
    (``"must be >= 0"``) and is followed by the value given."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"{message}, not {n}")
        return n
    return parse

"""Progress on the terminal for long commands: bars with a time estimate, a busy line.

Both write to stderr and only when it is a terminal and the command was not given
``--quiet``; a background thread redraws them every half second, so the elapsed time moves
on even while one item takes long (no command stays silent for more than 2 s). They erase
themselves when done or interrupted: on Ctrl-C the command line then prints its one
``error: interrupted`` line (exit code 130, :mod:`explicable.cli`), and as every output file
is written atomically at the end (:mod:`explicable.fileio`), no partial file is left.

    for rec in progress(records, total=len(records), desc="labelling", quiet=args.quiet):
        ...
    with busy("training", quiet=args.quiet):
        model.fit(records)
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

T = TypeVar("T")

#: seconds between two redraws
REFRESH_S = 0.5


def enabled(quiet: bool = False) -> bool:
    """True when progress is shown: stderr is a terminal and not ``quiet``."""
    return not quiet and sys.stderr.isatty()


class _Ticker:
    """Redraws a tqdm bar every :data:`REFRESH_S` seconds until stopped."""

    def __init__(self, bar: Any):
        self._bar = bar
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(REFRESH_S):
            try:
                self._bar.refresh()
            except Exception:  # the bar was closed under us
                return

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)


def progress(items: Iterable[T], total: int | None = None, desc: str = "",
             quiet: bool = False, unit: str = "it") -> Iterator[T]:
    """``items``, with a bar (count, rate, elapsed and estimated remaining time) on a
    terminal; the plain items otherwise."""
    if not enabled(quiet):
        yield from items
        return
    # on a terminal only: commands run off one do not import it
    from tqdm import tqdm

    bar = tqdm(items, total=total, desc=desc, unit=unit, leave=False, dynamic_ncols=True,
               file=sys.stderr, mininterval=REFRESH_S)
    ticker = _Ticker(bar)
    try:
        yield from bar
    finally:
        ticker.stop()
        bar.close()


@contextmanager
def busy(desc: str, quiet: bool = False) -> Iterator[None]:
    """A line ``desc: 12 s`` that counts the elapsed time of one long step whose progress
    cannot be measured (on a terminal only)."""
    if not enabled(quiet):
        yield
        return
    from tqdm import tqdm

    bar = tqdm(total=None, desc=desc, leave=False, dynamic_ncols=True, file=sys.stderr,
               bar_format="{desc}: {elapsed}", mininterval=REFRESH_S)
    ticker = _Ticker(bar)
    try:
        yield
    finally:
        ticker.stop()
        bar.close()

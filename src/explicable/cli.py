"""The ``explicable`` command line: one sub-command a module in :mod:`explicable.commands`."""

from __future__ import annotations

import _thread
import argparse
import importlib
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from explicable import __version__
from explicable.errors import InputError, NoPlanError

#: sub-command modules, each with ``register(subparsers)`` setting ``func`` on its parser
COMMANDS = (
    "plan",
    "validate",
    "generate",
    "measure",
    "train",
    "score",
    "select",
    "candidates",
    "records",
    "judge",
    "reproduce",
    "render",
    "label",
    "relabel",
    "explain",
)

#: what ``explicable --help`` says first and last (plain text: the terminal shows it as is)
DESCRIPTION = ("Explicable and predictable robot task plans: plan for PDDL problems, label "
               "plans as people do, learn how people label them, score and select plans, "
               "synthesize explicable plans (FF-EXPD) and explain them.")
EPILOG = ("'explicable COMMAND --help' lists a command's options. From Python: import "
          "explicable (docs/tutorial.md).")

#: seconds after which an interrupt Python ignored is delivered again (:func:`interrupts_kept`)
REDELIVER_S = 0.01


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one ``error:`` line with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"error: {self.prog}: {message}\n")
        raise SystemExit(2)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser, with every sub-command, or with ``only`` that one (its
    module alone is imported: ``explicable plan`` does not pay for the others' imports)."""
    parser = _Parser(prog="explicable", description=DESCRIPTION, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"explicable {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS if only is None else (only,):
        importlib.import_module(f"explicable.commands.{name}").register(sub)
    return parser


def requested_command(argv: list[str]) -> str | None:
    """The sub-command ``argv`` names (its first word that is not an option), if it is one
    of :data:`COMMANDS`; None otherwise (no word, ``--help``, an unknown name)."""
    for word in argv:
        if word in ("-h", "--help", "--version"):
            return None
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


class Terminated(BaseException):
    """SIGTERM (``kill``, ``timeout``, a cluster's scheduler), raised in the main thread as
    Ctrl-C's KeyboardInterrupt is: every ``finally`` runs, so the subprocesses a command
    waits for (Fast Downward, K*) are killed with it instead of running on orphaned, and no
    temporary file is left."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated


def _redeliver(signum: int) -> None:
    """Deliver ``signum`` again to the main thread, a moment later (from a timer thread:
    delivered at once, it would land in the hook that saw it ignored, and be ignored too)."""
    timer = threading.Timer(REDELIVER_S, _thread.interrupt_main, (signum,))
    timer.daemon = True
    timer.start()


@contextmanager
def interrupts_kept() -> Iterator[None]:
    """Ctrl-C and SIGTERM end the command, and are not lost where Python ignores
    exceptions: a KeyboardInterrupt raised in a finalizer, a weakref callback or an at-fork
    handler (e.g. logging's, after each ``fork`` of a subprocess) is only reported as
    "Exception ignored", and the command would run on to exit code 0. Inside this block
    SIGTERM raises :class:`Terminated` (in the main thread), and either signal, when it
    was ignored so, is delivered again to the main thread, where it ends the command."""
    previous = sys.unraisablehook

    def hook(unraisable: sys.UnraisableHookArgs) -> None:
        kind = unraisable.exc_type
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            _redeliver(signal.SIGINT)
        elif kind is not None and issubclass(kind, Terminated):
            _redeliver(signal.SIGTERM)
        else:
            previous(unraisable)

    main_thread = threading.current_thread() is threading.main_thread()
    term = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous
        if main_thread and term is not None:
            signal.signal(signal.SIGTERM, term)


def _process_age() -> float:
    """Seconds since this process started (Linux's ``/proc``; 0 where it cannot be told)."""
    try:
        with open("/proc/self/stat", encoding="ascii") as f:
            start_ticks = int(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime", encoding="ascii") as f:
            uptime = float(f.read().split()[0])
        return min(30.0, max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK")))
    except (OSError, ValueError, IndexError):
        return 0.0


def main(argv: list[str] | None = None) -> int:
    # what a command's --time-limit counts from: the process's start when this is the
    # command line's own process (not a call of main from Python)
    started = time.perf_counter() - (_process_age() if argv is None else 0.0)
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(requested_command(argv))
    args = parser.parse_args(argv)
    args.started = started
    try:
        with interrupts_kept():
            return int(args.func(args) or 0)
    except (InputError, NoPlanError) as exc:
        if args.debug:
            raise
        sys.stderr.write(f"error: {exc}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write("error: interrupted\n")
        return 130
    except Terminated:
        sys.stderr.write("error: terminated\n")
        return 128 + signal.SIGTERM
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

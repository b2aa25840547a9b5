"""Errors a user can cause: each becomes one ``error:`` line and exit code 2."""

from __future__ import annotations

from collections.abc import Container
from pathlib import Path


class InputError(Exception):
    """Bad input: a wrong file, line, flag or value.

    ``where`` names the file (and ``line`` the 1-based line) when known, so the message
    reads ``error: FILE:LINE: what is wrong``.
    """

    exit_code = 2

    def __init__(self, message: str, where: str | Path | None = None, line: int | None = None):
        self.message = message
        self.where = str(where) if where is not None else None
        self.line = line
        super().__init__(self.format())

    def format(self) -> str:
        place = ""
        if self.where is not None:
            place = self.where + (f":{self.line}" if self.line is not None else "") + ": "
        return place + self.message

    def of_record(self, rid: str, own: Container[str | None], where: str | Path | None = None,
                  line: int | None = None) -> InputError:
        """This error about dataset record ``rid`` as an error of the dataset ``where`` at
        ``line``: its message starts with the record's id, once. Where this error's own
        place is one of ``own`` (the names the record's own texts were read under, which
        are no files) it keeps only "problem line N" of it; another place (a domain file)
        stays in the message."""
        if self.where in own:
            at = f"problem line {self.line}: " if self.where is not None \
                and self.line is not None else ""
            text = at + self.message
        else:
            text = self.format()
        if not text.startswith(f"record {rid!r}"):
            text = f"record {rid!r}: {text}"
        return type(self)(text, where, line)


class NotFittedError(InputError, AttributeError):
    """A learned model used before it was fitted (or loaded): call ``fit`` first.

    Also an :class:`AttributeError`, as scikit-learn's, so ``hasattr(model, "crf_")`` is
    False on an unfitted model."""


class UnsupportedFeature(InputError):
    """A PDDL feature the toolkit does not handle (named in the message)."""


class NoPlanError(Exception):
    """A negative answer: the task is unsolvable or a limit was exhausted (exit code 1)."""

    exit_code = 1

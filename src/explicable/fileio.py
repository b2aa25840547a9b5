"""Atomic file writes: a file is either its old or its complete new content, never half."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from explicable.errors import InputError

#: the process's file-creation mask, read once at import (reading it means setting it)
_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    A folder is refused; a device or pipe that exists (``/dev/stdout``) is written into
    directly, as a rename would replace it with a regular file. The file gets the
    permissions of the file it replaces, or those a new file gets (``0o666`` less the
    umask), not the temporary file's private ``0o600``."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", p) from None
    if mode is not None and stat.S_ISDIR(mode):
        raise InputError("cannot write: it is a directory", p)
    if mode is not None and not stat.S_ISREG(mode):
        try:
            with p.open("wb") as fh:
                fh.write(data)
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", p) from None
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", p) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), stat.S_IMODE(mode) if mode is not None else 0o666 & ~_UMASK)
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except OSError as exc:  # a full disk, or the path became a folder meanwhile
        Path(tmp).unlink(missing_ok=True)
        raise InputError(f"cannot write: {exc.strerror or exc}", p) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def refuse_input_as_output(out: str | Path | None, *inputs: str | Path | None) -> None:
    """:class:`InputError` naming ``out`` when it is one of the ``inputs`` (existing files):
    writing it would destroy what the command reads (a model over its dataset, a plan
    over its problem, a dataset over the labelling database)."""
    if out is None or not os.path.exists(out):
        return
    for inp in inputs:
        if inp is None:
            continue
        try:
            same = os.path.samefile(out, inp)
        except OSError:  # the input does not exist (or cannot be looked at)
            continue
        if same:
            raise InputError(f"cannot write: it is the input file {inp}; choose another "
                             "output file", out)

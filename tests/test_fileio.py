"""Atomic writes (fileio.py): the whole new content or the old, with the permissions a
file written in place would have."""

from __future__ import annotations

import os
import stat

import pytest

from explicable import fileio
from explicable.errors import InputError


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_a_new_file_gets_the_umask_and_a_replaced_file_keeps_its_mode(tmp_path, monkeypatch):
    monkeypatch.setattr(fileio, "_UMASK", 0o022)
    out = tmp_path / "new.jsonl"
    fileio.atomic_write_text(out, "one\n")
    assert out.read_text() == "one\n" and mode(out) == 0o644  # not mkstemp's 0o600
    monkeypatch.setattr(fileio, "_UMASK", 0o077)
    other = tmp_path / "private.jsonl"
    fileio.atomic_write_text(other, "x")
    assert mode(other) == 0o600
    os.chmod(out, 0o640)
    fileio.atomic_write_text(out, "two\n")
    assert out.read_text() == "two\n" and mode(out) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.jsonl", "private.jsonl"]


def test_the_umask_read_at_import_is_the_process_one():
    current = os.umask(0)
    os.umask(current)
    assert current == fileio._UMASK


def test_a_folder_is_refused_and_a_pipe_is_written_into(tmp_path):
    with pytest.raises(InputError, match="it is a directory"):
        fileio.atomic_write_text(tmp_path, "x")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    try:
        fileio.atomic_write_text(fifo, "through\n")
        assert os.read(reader, 100) == b"through\n"
    finally:
        os.close(reader)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)

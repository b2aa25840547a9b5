"""Progress on a terminal (console.py): shown only on a terminal, redrawn while one item
takes long, so no command stays silent for more than 2 s."""

from __future__ import annotations

import fcntl
import os
import pty
import select
import struct
import subprocess
import sys
import termios
import time

CODE = """
import time
from explicable.console import busy, progress
for _ in progress(range(2), 2, "items", unit="item"):
    time.sleep(2.5)
with busy("one step"):
    time.sleep(2.5)
"""


def chunks_on_a_terminal(code: str) -> list[tuple[float, bytes]]:
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=slave,
                            stdout=subprocess.DEVNULL)
    os.close(slave)
    out = []
    while True:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                data = os.read(master, 4096)
            except OSError:
                break
            if not data:
                break
            out.append((time.monotonic(), data))
        elif proc.poll() is not None:
            break
    proc.wait(timeout=10)
    os.close(master)
    return out


def test_redrawn_while_an_item_takes_long():
    out = chunks_on_a_terminal(CODE)
    text = b"".join(d for _, d in out)
    assert b"items" in text and b"one step" in text
    times = [t for t, _ in out]
    assert max(b - a for a, b in zip(times, times[1:], strict=False)) < 2.0


def test_nothing_when_not_a_terminal():
    proc = subprocess.run([sys.executable, "-c", CODE.replace("2.5", "0.1")],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0 and proc.stderr == ""


class _InterruptOnDelete:
    def __del__(self):
        raise KeyboardInterrupt


def test_an_interrupt_python_ignores_is_delivered_again():
    """A Ctrl-C that lands in a finalizer (or an at-fork handler, as logging's after a
    subprocess's fork) is only reported as "Exception ignored" by Python; the command line
    delivers it again, so the command ends with exit code 130 rather than running on."""
    import pytest

    from explicable.cli import interrupts_kept

    with pytest.raises(KeyboardInterrupt), interrupts_kept():
        _InterruptOnDelete()
        end = time.monotonic() + 5
        while time.monotonic() < end:
            pass
    hook = sys.unraisablehook
    with interrupts_kept():
        pass
    assert sys.unraisablehook is hook

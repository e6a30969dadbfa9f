"""Keeping native libraries' prints off standard output, so that ``--json`` output stays parseable
(PyBullet's client prints ``argv[0]=`` on file descriptor 1 when it connects)."""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_LIBC = ctypes.CDLL(None)


@contextmanager
def native_stdout_to_stderr() -> Iterator[None]:
    """Within the block, file descriptor 1 (and so every child process started in it) writes to
    standard error; Python's ``sys.stdout`` is flushed first and restored after."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        _LIBC.fflush(None)  # C's stdout buffer holds native prints until flushed: send them to stderr
        os.dup2(saved, 1)
        os.close(saved)

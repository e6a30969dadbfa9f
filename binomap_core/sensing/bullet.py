"""PyBullet without its native prints: the one import and the one way to open a client.

PyBullet's C library writes ``pybullet build time: ...`` on standard error when the module is
imported, and ``argv[0]=`` on standard output whenever a ``BulletClient`` connects (the client
passes an empty options string, which the library echoes back argument by argument). Neither is
an error, and a command's output has no place for them. Importing this module imports PyBullet
with file descriptors 1 and 2 pointed at ``/dev/null``, so every later ``import pybullet`` in the
process is silent; :func:`bullet_client` connects the same way. Failures still reach the user:
PyBullet reports them as Python exceptions, raised after the descriptors are restored.

``binomap_core.sensing`` imports this module before its renderer, so importing any of sensing
quiets the banner; the CLI imports it before any command module.
"""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pybullet_utils.bullet_client import BulletClient

_LIBC = ctypes.CDLL(None)


def _flush() -> None:
    """Flush Python's standard streams and every C ``FILE`` buffer, so that what was written so far
    goes where its descriptor pointed when it was written."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    _LIBC.fflush(None)


@contextmanager
def native_output_to(target_fd: int, *fds: int) -> Iterator[None]:
    """Within the block, the file descriptors ``fds`` write where ``target_fd`` does.

    This covers native code's writes and every child process started in the block (it inherits
    the descriptors). Python's and C's buffers are flushed on entry and on exit, so earlier output
    lands where it was meant to and the block's own output lands on ``target_fd``.
    """
    _flush()
    saved = [os.dup(fd) for fd in fds]
    try:
        for fd in fds:
            os.dup2(target_fd, fd)
        yield
    finally:
        _flush()
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


@contextmanager
def silenced(*fds: int) -> Iterator[None]:
    """Within the block, the file descriptors ``fds`` write to ``/dev/null``."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        with native_output_to(devnull, *fds):
            yield
    finally:
        os.close(devnull)


with silenced(1, 2):  # the build-time banner; later imports of pybullet find it loaded
    importlib.import_module("pybullet")


def bullet_client(mode: int | None = None) -> BulletClient:
    """A new ``pybullet_utils.bullet_client.BulletClient`` in ``mode`` (default ``pybullet.DIRECT``,
    headless), connected without the ``argv[0]=`` line it prints on standard output.

    Raises:
        pybullet.error: the physics server could not be started (e.g. no display for GUI mode).
    """
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

    with silenced(1):
        return BulletClient(connection_mode=pybullet.DIRECT if mode is None else mode)

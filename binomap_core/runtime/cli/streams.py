"""What the CLI does with native libraries' output, so that a command prints only its own.

PyBullet's own banner and connect lines never get this far (:mod:`binomap_core.sensing.bullet`).
A command's handler runs with file descriptor 1 on standard error, so that whatever else native
code prints there (the physics engine's URDF warnings, say) stays off ``--json`` output but still
shows.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from binomap_core.sensing.bullet import native_output_to


@contextmanager
def native_stdout_to_stderr() -> Iterator[None]:
    """Within the block, file descriptor 1 (and so every child process started in it) writes to
    standard error; Python's ``sys.stdout`` is flushed first and restored after."""
    with native_output_to(2, 1):
        yield

"""The built-in task pairs, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_task_pairs() -> list[Any]:
    """The paper's eight object-task pairs."""
    from binomap_core.tasks.pairs import task_pairs

    return list(task_pairs())

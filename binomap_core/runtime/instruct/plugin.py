"""The built-in task planners, registered through the ``binomap_task_planners`` hook like a
plugin's."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_task_planners() -> list[Any]:
    """``grammar``: the deterministic semantic parser, no model."""
    from binomap_core.runtime.instruct.grammar import GrammarPlanner

    return [GrammarPlanner()]

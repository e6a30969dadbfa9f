"""Registers the ``transformers`` task planner (:class:`.planner.LanguageModelPlanner`); torch and
transformers are imported only when it first proposes."""

from __future__ import annotations

from binomap_core.plugins import hookimpl
from binomap_core.runtime.instruct.base import TaskPlanner
from binomap_core.runtime.instruct.language_model.planner import LanguageModelPlanner


@hookimpl
def binomap_task_planners() -> list[TaskPlanner]:
    """The ``transformers`` planner."""
    return [LanguageModelPlanner()]

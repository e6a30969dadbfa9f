"""The YAML task composer: task files, their step types and predicates, loaded and checked before
anything moves (``docs/composing-tasks.md``)."""

from __future__ import annotations

from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import ConditionKeys, Recovery, StepKeys, TaskFile
from binomap_core.runtime.compose.load import load_task
from binomap_core.runtime.compose.predicates import Predicate, PredicateArgs
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.schema import task_json_schema
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import Binding, Condition, Location, ObjectRef, Resolved, Step, Task

__all__ = [
    "Binding",
    "Catalog",
    "Condition",
    "ConditionKeys",
    "Location",
    "ObjectRef",
    "Predicate",
    "PredicateArgs",
    "Recovery",
    "Resolved",
    "Step",
    "StepContext",
    "StepKeys",
    "StepType",
    "Task",
    "TaskFile",
    "load_task",
    "task_json_schema",
]

"""The YAML task composer: task files, their step types and predicates, loaded and checked before
anything moves, planned (:func:`plan`, the dry-run) and run closed loop (:func:`run`)
(``docs/composing-tasks.md``).

:func:`plan`, :func:`run`, :func:`placed_anew` and their result types are imported on first use:
they bring the physics and the planners, which loading and validating a task does not need.
"""

from __future__ import annotations

import importlib
from typing import Any

from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import ConditionKeys, Recovery, StepKeys, TaskFile
from binomap_core.runtime.compose.load import load_task
from binomap_core.runtime.compose.predicates import Predicate, PredicateArgs
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.schema import task_json_schema
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import Binding, Condition, Location, ObjectRef, Resolved, Step, Task

_LAZY = {
    "plan": "binomap_core.runtime.compose.planning",
    "TaskPlan": "binomap_core.runtime.compose.planning",
    "MotionPlan": "binomap_core.runtime.compose.motions",
    "run": "binomap_core.runtime.compose.closed_loop",
    "Event": "binomap_core.runtime.compose.closed_loop",
    "Record": "binomap_core.runtime.compose.record",
    "StepRecord": "binomap_core.runtime.compose.record",
    "Attempt": "binomap_core.runtime.compose.record",
    "placed_anew": "binomap_core.runtime.compose.placement",
    "read_log": "binomap_core.runtime.compose.log",
}
"""Names of the planning and running API, and the modules that hold them."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Attempt",
    "Binding",
    "Catalog",
    "Condition",
    "ConditionKeys",
    "Event",
    "Location",
    "MotionPlan",
    "ObjectRef",
    "Predicate",
    "PredicateArgs",
    "Record",
    "Recovery",
    "Resolved",
    "Step",
    "StepContext",
    "StepKeys",
    "StepRecord",
    "StepType",
    "Task",
    "TaskFile",
    "TaskPlan",
    "load_task",
    "placed_anew",
    "plan",
    "read_log",
    "run",
    "task_json_schema",
]

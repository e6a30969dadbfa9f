"""From an instruction in words to a validated task: the task planner plugin kind
(:class:`TaskPlanner`), what it is given and gives back, the scene as perceived (:func:`observe`),
and the checks every proposal goes through before it is written (:func:`plan_instruction`)
(``docs/planners.md``).

:func:`plan_instruction` and :class:`DryRunner` are imported on first use, and
:func:`binomap_core.runtime.instruct.observe.observe` lives in its module: they bring the physics,
which a planner does not need.
"""

from __future__ import annotations

import importlib
from typing import Any

from binomap_core.runtime.instruct.base import (
    PRIMITIVES_DIR,
    Critique,
    ObservedObject,
    PlanRefused,
    PlanRequest,
    Refusal,
    SceneObservation,
    TaskPlanner,
)

_LAZY = {
    "plan_instruction": "binomap_core.runtime.instruct.pipeline",
    "PlanResult": "binomap_core.runtime.instruct.pipeline",
    "PlanFailed": "binomap_core.runtime.instruct.pipeline",
    "Attempt": "binomap_core.runtime.instruct.pipeline",
    "DryRunner": "binomap_core.runtime.instruct.pipeline",
}
"""Names that bring the physics, and the modules that hold them."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "PRIMITIVES_DIR",
    "Attempt",
    "Critique",
    "DryRunner",
    "ObservedObject",
    "PlanFailed",
    "PlanRefused",
    "PlanRequest",
    "PlanResult",
    "Refusal",
    "SceneObservation",
    "TaskPlanner",
    "plan_instruction",
]

"""From an instruction in words to a validated task: the task planner plugin kind
(:class:`TaskPlanner`) and what it is given and gives back (``docs/planners.md``)."""

from __future__ import annotations

from binomap_core.runtime.instruct.base import (
    Critique,
    ObservedObject,
    PlanRefused,
    PlanRequest,
    SceneObservation,
    TaskPlanner,
)

__all__ = ["Critique", "ObservedObject", "PlanRefused", "PlanRequest", "SceneObservation", "TaskPlanner"]

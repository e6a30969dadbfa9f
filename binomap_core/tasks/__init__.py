"""Registered object-task pairs: skill, object category, initial state and success predicate."""

from binomap_core.scenes.region import PlacementRegion
from binomap_core.tasks.model import (
    NARROW,
    NARROW_YAWED,
    SettledState,
    TaskPair,
    check_task_pair,
    find_task_pair,
    get_task_pair,
)
from binomap_core.tasks.predicates import (
    FaceGoal,
    Goal,
    PushGoal,
    TargetGoal,
    UprightGoal,
    judge_common,
)

__all__ = [
    "NARROW",
    "NARROW_YAWED",
    "FaceGoal",
    "Goal",
    "PlacementRegion",
    "PushGoal",
    "SettledState",
    "TargetGoal",
    "TaskPair",
    "UprightGoal",
    "check_task_pair",
    "find_task_pair",
    "get_task_pair",
    "judge_common",
]

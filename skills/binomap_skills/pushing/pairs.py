"""The pushing skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.scenes.model import PhysicsSettings
from binomap_core.tasks.model import NARROW_YAWED, TaskPair
from binomap_core.tasks.predicates import PushGoal

PUSH_DISTANCE_M = 0.10
"""How far the heavy basket is pushed, along its own length axis (task +x at zero yaw) [m]."""


def task_pairs() -> list[TaskPair]:
    """The pushing skill's task pairs."""
    return [
        TaskPair(
            "pushing-heavy_basket",
            "pushing",
            SkillCategory.COOPERATIVE,
            None,
            "heavy_basket",
            "upright",
            PushGoal((PUSH_DISTANCE_M, 0.0)),
            NARROW_YAWED,
            "push a heavy basket with a loose load a set distance without tipping the load",
            physics=PhysicsSettings(solver_iterations=50),
        ),
    ]

"""The poking skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.tasks.model import YAWED, TaskPair
from binomap_core.tasks.predicates import UprightGoal

MUG_ARC_SCALE = False
"""Whether stage 3 scales the mug's poke arc with its length ((D + δ) / D): not.

The toppled cup's poke gains from it; the mug's, over its category (10 trials per instance, seed
0), does not: with it 38/60 (the tall and slim mugs 0/10, not upright; the jumbo 9/10), without it
50/60 (the jumbo 0/10, over-compression), both measured before poking's ``tip_carry``, which took
the translated poke to 60/60 (the scaled arc with the carry was not measured). Why the mug differs
from the cup was not found."""


def task_pairs() -> list[TaskPair]:
    """The poking skill's task pairs."""
    return [
        TaskPair(
            "poking-cup",
            "poking",
            SkillCategory.SINGLE_ARM,
            "right",
            "cup",
            "toppled",
            UprightGoal(),
            YAWED,
            "upright a toppled plastic cup by hooking its rim through the mouth with a fingertip",
        ),
        TaskPair(
            "poking-mug",
            "poking",
            SkillCategory.SINGLE_ARM,
            "right",
            "mug",
            "toppled",
            UprightGoal(),
            YAWED,
            "upright a toppled ceramic mug with a handle",
            hyperparameters={"arc_scale": MUG_ARC_SCALE},
        ),
    ]

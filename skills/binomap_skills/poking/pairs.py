"""The poking skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.tasks.model import NARROW_YAWED, TaskPair
from binomap_core.tasks.predicates import UprightGoal

MUG_ARC_SCALE = False
"""Whether stage 3 scales the mug's poke arc with its length ((D + δ) / D): not.

The cup's poke arc is scaled with the cup's length; the mug's poke is only translated onto the new
mouth (and carried on with the tipping mug by poking's ``tip_carry``). The mug's category uprights
more mugs so (the measurements are in docs/skills-benchmark.md); why the mug differs from the cup
is not known."""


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
            NARROW_YAWED,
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
            NARROW_YAWED,
            "upright a toppled ceramic mug with a handle",
            hyperparameters={"arc_scale": MUG_ARC_SCALE},
        ),
    ]

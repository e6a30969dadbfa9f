"""The pushing skill's task pairs (the paper's Table A), each defined once."""

from __future__ import annotations

from binomap_core.models import SkillCategory
from binomap_core.scenes.model import PhysicsSettings
from binomap_core.tasks.model import YAWED, TaskPair
from binomap_core.tasks.predicates import PushGoal

PUSH_DISTANCE_M = 0.10
"""How far the heavy basket is pushed, along its own length axis (task +x at zero yaw) [m]."""
PUSH_SIZE_RULE = "proportional"
"""Stage 3's size rule for the push: the hands' gap scales with the basket's width, so that they
keep their fraction of the near wall.

The hands push the near wall at 15 cm apart on the 22 cm basket; ``symmetric``, the pushing
skill's default, closes them by the whole width change, and on the narrower baskets the wrists
came within the inter-arm gap (small 6/8, deep 7/8; wide, long and square 8/8 each: 8 trials per
instance at seed 0). ``proportional``: small 8/8, deep 7/8, the others 8/8."""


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
            YAWED,
            "push a heavy basket with a loose load a set distance without tipping the load",
            physics=PhysicsSettings(solver_iterations=50),
            hyperparameters={"size_rule": PUSH_SIZE_RULE},
        ),
    ]

"""Poking (single arm with handedness): upright a toppled cup or mug by hooking its inner wall
through the mouth. The other arm stays parked."""

from __future__ import annotations

import numpy as np

from binomap_core.models import Arm, BimanualPrimitive, SkillCategory
from binomap_core.skill import Hyperparameters, Skill, approach_direction
from binomap_core.skill.base import path_length


class PokingHyperparameters(Hyperparameters):
    """Poking's own key, and its default of stage 3's ``tip_carry``.

    Fields:
        idle_travel_m: the farthest the idle arm may travel [m].
        tip_carry: on: stage 3 carries the hand on with the object as it tips over its far bottom
            edge; translated with the contact alone, the poke of a larger mug ends on its stood rim
            (over-compression).
    """

    idle_travel_m: float = 0.02
    tip_carry: bool = True


class PokingSkill(Skill):
    """Single-arm poking. Size rule: the arm is translated along its approach direction by -δ/2
    (δ measured along that direction) and its arc scaled by (D + δ) / D, and it is carried on with
    the object as that tips over its far bottom edge (``tip_carry``); placement: dx, dy and yaw (the
    toppled object's mouth direction)."""

    name = "poking"
    description = "upright a toppled cup or mug by hooking the inner wall through the mouth (one arm)"
    category = SkillCategory.SINGLE_ARM
    primary_arm = "right"
    task_pairs = ("poking-cup", "poking-mug")
    size_rule = "approach_shift"
    verbs = (
        "poke",
        "poke upright",
        "stand up",
        "stand upright",
        "set upright",
        "put upright",
        "upright",
        "right",
        "tip up",
    )
    hyperparameters = PokingHyperparameters

    def yaw_matters(self, category: str | None) -> bool:
        """Always: a toppled cup or mug lies on its side, and which way its mouth faces on the table
        is where the hook must enter (an upright cup's yaw would not matter)."""
        return True

    def measuring_direction(self, primitive: BimanualPrimitive) -> np.ndarray:
        """The primary arm's horizontal approach direction towards o_base's centroid (3,) [-]."""
        return approach_direction(primitive, primitive.primary_arm or self.primary_arm or "right")

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The idle arm travels at most ``idle_travel_m`` [m]."""
        limit = float(self.hyperparameter_values(primitive.hyperparameters)["idle_travel_m"])
        idle: Arm = "left" if (primitive.primary_arm or self.primary_arm) == "right" else "right"
        travel = path_length(primitive.arm(idle).positions)
        return (
            [f"idle {idle} arm travels {travel * 1000:.0f} mm > {limit * 1000:.0f} mm"]
            if travel > limit
            else []
        )

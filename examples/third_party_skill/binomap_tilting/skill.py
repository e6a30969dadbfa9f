"""The ``tilting`` skill: one arm pushes a standing box's top edge until it tips onto its large face."""

from __future__ import annotations

import numpy as np

from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.skill import Hyperparameters, Skill, approach_direction


class TiltingHyperparameters(Hyperparameters):
    """Tilting's key: ``min_stroke_m``, how far the stroke must advance towards the box [m]."""

    min_stroke_m: float = 0.02


class TiltingSkill(Skill):
    """Single-arm tilting (right hand).

    Parameterisation: the characteristic dimension is the box's thickness along the arm's approach,
    and δ_size changes the motion through the size rule ``stroke_scale`` (:mod:`binomap_tilting.rules`,
    registered by the same plugin). Placement: dx, dy and yaw (a box's orientation matters).
    Constraint: the stroke pushes towards the box.
    """

    name = "tilting"
    description = "tilt a standing thin box onto its large face by pushing its top edge (one arm)"
    category = SkillCategory.SINGLE_ARM
    primary_arm = "right"
    task_pairs = ("tilting-box",)
    size_rule = "stroke_scale"
    verbs = ("tilt", "tip over")
    hyperparameters = TiltingHyperparameters

    def measuring_direction(self, primitive: BimanualPrimitive) -> np.ndarray:
        """The pushing arm's horizontal approach direction (3,) [-]."""
        return approach_direction(primitive, primitive.primary_arm or "right")

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The arm's stroke advances at least ``min_stroke_m`` [m] towards the box."""
        arm = primitive.primary_arm or "right"
        pos = primitive.arm(arm).positions
        advance = float(((pos - pos[0]) @ self.measuring_direction(primitive)).max())
        limit = float(self.hyperparameter_values(primitive.hyperparameters)["min_stroke_m"])
        return (
            []
            if advance >= limit
            else [f"the stroke advances {advance * 1000:.0f} mm < {limit * 1000:.0f} mm"]
        )

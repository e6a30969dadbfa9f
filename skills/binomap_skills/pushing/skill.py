"""Pushing (dual-arm cooperative): push a heavy basket with a load a set distance without tipping it."""

from __future__ import annotations

import math

import numpy as np

from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.skill import Hyperparameters
from binomap_core.skill.base import Skill


class PushingHyperparameters(Hyperparameters):
    """Pushing's key: ``max_heading_difference_rad``, the largest angle between the two hands' net
    horizontal displacements [rad]."""

    max_heading_difference_rad: float = math.radians(30.0)


class PushingSkill(Skill):
    """Cooperative pushing; placement: dx, dy and yaw (a basket's orientation matters).

    Size rule ``proportional``: the hands' gap along the wall scales with the object's width, so
    that they keep their fraction of the near wall. The hands push a wall wider than their gap;
    closed by the whole width change (``symmetric``), they would come within the inter-arm gap on
    a narrower object.
    """

    name = "pushing"
    description = "push a heavy basket a set distance with both hands without tipping its load"
    category = SkillCategory.COOPERATIVE
    task_pairs = ("pushing-heavy_basket",)
    size_rule = "proportional"
    verbs = ("push", "shove", "slide")
    hyperparameters = PushingHyperparameters

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """Both hands move the same way: their net horizontal displacements differ in heading by at
        most ``max_heading_difference_rad`` [rad]."""
        limit = float(self.hyperparameter_values(primitive.hyperparameters)["max_heading_difference_rad"])
        moves = [
            (primitive.arm(a).positions[-1] - primitive.arm(a).positions[0])[:2] for a in ("left", "right")
        ]
        norms = [float(np.linalg.norm(m)) for m in moves]
        if min(norms) < 1e-6:
            return ["both arms must push: an arm ends where it started"]
        angle = math.acos(max(-1.0, min(1.0, float(np.dot(moves[0], moves[1])) / (norms[0] * norms[1]))))
        if angle > limit:
            return [f"the arms push {math.degrees(angle):.0f} deg apart (> {math.degrees(limit):.0f} deg)"]
        return []

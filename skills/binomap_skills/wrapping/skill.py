"""Wrapping (dual-arm cooperative): carry a smooth ball between both hands, or turn a face-down
basket face-up, holding the object from both sides."""

from __future__ import annotations

from binomap_core.models import BimanualPrimitive, SkillCategory
from binomap_core.skill.base import Skill


class WrappingSkill(Skill):
    """Cooperative wrapping. Size rule: the inter-arm distance changes by δ symmetrically (δ/2 per
    arm); placement: dx, dy, and yaw for the basket (not the ball)."""

    name = "wrapping"
    description = "move a ball or reorient a basket by holding it from both sides (and below)"
    category = SkillCategory.COOPERATIVE
    task_pairs = ("wrapping-ball", "wrapping-basket")
    size_rule = "symmetric"
    verbs = ("wrap", "turn over", "turn face up", "turn upright")

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The arms start on opposite sides of o_base: the left arm on the side the base object's
        measuring direction points to (task +y before any yaw), the right arm on the other."""
        u = primitive.base_object.direction
        c = primitive.base_object.centroid
        left = float((primitive.left.positions[0] - c) @ u)
        right = float((primitive.right.positions[0] - c) @ u)
        if not (left > 0.0 > right):
            return [
                f"the arms do not start on opposite sides of the object (left {left:+.3f} m, right {right:+.3f} m)"
            ]
        return []

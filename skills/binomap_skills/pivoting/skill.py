"""Pivoting (one arm manipulates, one stabilises): flip an upside-down bowl upright, raise a thin box
to standing, help a lying bottle up."""

from __future__ import annotations

from binomap_core.models import BimanualPrimitive, SkillCategory, other_arm
from binomap_core.skill.base import Skill, path_length


class PivotingSkill(Skill):
    """Primary/support pivoting; placement: dx, dy, and yaw for the box and the bottle.

    Size rule ``pivot_frame``: for an object raised about its bottom edge at the support (the lying
    box and bottle), both hands are mapped in the frame of the object as it turns about that edge.
    The learned primary rides one point of the object through the whole turn (just inside a box's
    near face, a bottle's cap end) and the support pins the far top corner; a rule that scales the
    arc about the support and then raises or scales it as a whole (Eq. 4's ``primary_scale`` with a
    height rule) would end the primary above or inside a new object, while in the turning frame it
    rides the same point of it. The near face moves by the whole object's length change along the
    measuring direction, since Eq. 5's slice at the contact height misses a bottle's neck. The bowl
    flip, whose hands squeeze and carry the bowl, names ``symmetric`` instead.
    """

    name = "pivoting"
    description = "flip a bowl, raise a thin box, help a bottle up: one arm pivots, one stabilises"
    category = SkillCategory.PRIMARY_SUPPORT
    primary_arm = "right"
    task_pairs = ("pivoting-bowl", "pivoting-box", "pivoting-bottle")
    size_rule = "pivot_frame"
    verbs = (
        "pivot",
        "flip",
        "flip over",
        "flip upright",
        "turn over",
        "turn upright",
        "turn right side up",
        "right",
    )

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The support arm travels no farther than the primary arm."""
        primary = primitive.primary_arm or "right"
        support = other_arm(primary)
        p, s = path_length(primitive.arm(primary).positions), path_length(primitive.arm(support).positions)
        if s > p:
            return [
                f"support {support} arm travels {s * 1000:.0f} mm, more than the primary's {p * 1000:.0f} mm"
            ]
        return []

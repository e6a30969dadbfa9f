"""Pivoting (one arm manipulates, one stabilises): flip an upside-down bowl upright, raise a thin box
to standing, help a lying bottle up."""

from __future__ import annotations

from binomap_core.models import BimanualPrimitive, SkillCategory, other_arm
from binomap_core.skill.base import Skill, path_length
from binomap_core.stages.adapt import SizeRule


class PivotingSkill(Skill):
    """Primary/support pivoting. Size rule: Eq. 4 with s = (span + δ) / span scales the moving arm's
    trajectory relative to the support arm, whose motion keeps its shape; placement: dx, dy, and
    yaw for the box and the bottle."""

    name = "pivoting"
    description = "flip a bowl, raise a thin box, help a bottle up: one arm pivots, one stabilises"
    category = SkillCategory.PRIMARY_SUPPORT
    primary_arm = "right"
    task_pairs = ("pivoting-bowl", "pivoting-box", "pivoting-bottle")
    size_rule = SizeRule.PRIMARY_SCALE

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

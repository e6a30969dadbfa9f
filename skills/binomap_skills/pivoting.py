"""Pivoting (one arm manipulates, one stabilises): flip an upside-down bowl upright, raise a thin box
to standing, help a lying bottle up."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from binomap_core.models import Arm, BimanualPrimitive, SkillCategory
from binomap_core.models.primitive import HyperValue
from binomap_core.stages.adapt import SizeRule
from binomap_skills.base import Skill, path_length

N_ANCHORS = 8
"""Stage 2's intermediate orientation anchors n for pivoting [-] (the paper's default is 3).

A pivot turns the hands 75-90 deg in one part of the motion and rests before and after (the bowl
turns in 3 s of its 7.5 s window). Anchors are chosen by positional error, blind to where the turn
starts and ends, so SLERP between 3 of them cuts the turn's corners: the bowl's refined orientation
error over seeds 0-9 of the synthetic demonstrator was 3.5-9.8 deg, of which SLERP through the true
orientations at the same anchor times accounts for 2.7-9.1 deg. With n = 8 it is 2.4-4.5 deg, the
box's 2.4-3.5 deg and the bottle's 2.6-3.1 deg (README, stages 1-2 accuracy)."""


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
    hyperparameters: ClassVar[Mapping[str, HyperValue]] = {"n_anchors": N_ANCHORS}

    def motion_constraints(self, primitive: BimanualPrimitive) -> list[str]:
        """The support arm travels no farther than the primary arm."""
        primary = primitive.primary_arm or "right"
        support: Arm = "left" if primary == "right" else "right"
        p, s = path_length(primitive.arm(primary).positions), path_length(primitive.arm(support).positions)
        if s > p:
            return [
                f"support {support} arm travels {s * 1000:.0f} mm, more than the primary's {p * 1000:.0f} mm"
            ]
        return []

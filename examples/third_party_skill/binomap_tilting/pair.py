"""The ``tilting-box`` task pair and its own success predicate."""

from __future__ import annotations

import math
from dataclasses import dataclass

from binomap_core.models import SkillCategory
from binomap_core.tasks import Goal, PlacementRegion, SettledState, TaskPair
from binomap_core.verifiers import Verdict


@dataclass(frozen=True)
class LyingFlatGoal(Goal):
    """The box rests on one of its two large faces: its thickness axis (body x) within
    ``tolerance_deg`` [deg] of vertical."""

    tolerance_deg: float = 20.0

    def judge(self, state: SettledState) -> Verdict:
        """Body x within the tolerance of world up or down."""
        off = math.degrees(math.acos(min(1.0, abs(float(state.final_pose[2, 0])))))
        return (
            Verdict(True) if off <= self.tolerance_deg else Verdict(False, f"not lying flat ({off:.0f} deg)")
        )

    def describe(self) -> str:
        """One line for people."""
        return f"lying on a large face within {self.tolerance_deg:g} deg"


TILTING_BOX = TaskPair(
    "tilting-box",
    "tilting",
    SkillCategory.SINGLE_ARM,
    "right",
    "box",
    "upright",
    LyingFlatGoal(),
    PlacementRegion.centred(0.03, 0.03, math.radians(10.0)),
    "tilt a standing thin box onto its large face",
)

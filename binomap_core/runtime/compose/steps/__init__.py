"""The built-in step types, registered through the ``binomap_composer_steps`` hook by
:mod:`binomap_core.runtime.builtin` like a plugin's."""

from __future__ import annotations

from typing import Any

from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.steps.disturb import DisturbStep
from binomap_core.runtime.compose.steps.flow import ForEachStep, IncludeStep, SequenceStep
from binomap_core.runtime.compose.steps.handling import GraspStep, LiftStep, PlaceStep, PourStep, ReleaseStep
from binomap_core.runtime.compose.steps.skill import SkillStep
from binomap_core.runtime.compose.steps.world import CheckStep, MoveStep, PerceiveStep

BUILTIN_STEP_TYPES: tuple[StepType[Any], ...] = (
    PerceiveStep(),
    SkillStep(),
    MoveStep(),
    CheckStep(),
    SequenceStep(),
    ForEachStep(),
    IncludeStep(),
    DisturbStep(),
    GraspStep(),
    LiftStep(),
    PlaceStep(),
    ReleaseStep(),
    PourStep(),
)
"""One instance of each built-in step type."""

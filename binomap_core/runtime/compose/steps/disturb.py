"""The built-in ``disturb`` step, for tests and demonstrations of recovery: a rod driven by velocity
through an object, so that contact knocks it over or away."""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import Field

from binomap_core.runtime.compose.keys import StepKeys
from binomap_core.runtime.compose.resolve import StepContext
from binomap_core.runtime.compose.step_type import StepType
from binomap_core.runtime.compose.task import ObjectRef, Resolved


class DisturbKeys(StepKeys):
    """``disturb: OBJECT``: a vertical rod, its bottom ``height_m`` above the table top, sweeps
    horizontally through the object along ``heading_deg`` (task frame: 0 is +x, away from the
    demonstrator; 90 is +y, towards the left arm) at ``speed_m_s``, to ``travel_m`` past the
    object's centre."""

    disturb: str = Field(min_length=1)
    heading_deg: float = Field(default=0.0, ge=-360.0, le=360.0)
    height_m: float = Field(default=0.04, ge=0.0, le=0.5)
    speed_m_s: float = Field(default=0.2, gt=0.0, le=1.0)
    travel_m: float = Field(default=0.05, ge=0.0, le=0.5)


@dataclass(frozen=True)
class Disturbance:
    """A resolved ``disturb``: the ``object``, the push's heading [rad], the rod's bottom above the
    table [m], its speed [m/s] and how far past the object's centre it goes [m]."""

    object: ObjectRef
    heading_rad: float
    height_m: float
    speed_m_s: float
    travel_m: float


class DisturbStep(StepType[DisturbKeys]):
    """``disturb``: knock an object with a rod, by contact only."""

    name = "disturb"
    model = DisturbKeys

    def resolve(self, keys: DisturbKeys, ctx: StepContext) -> Resolved[Disturbance]:
        """The object must be a scene object or a bound name."""
        target = ctx.object("disturb", keys.disturb)
        return Resolved(
            Disturbance(target, math.radians(keys.heading_deg), keys.height_m, keys.speed_m_s, keys.travel_m)
        )

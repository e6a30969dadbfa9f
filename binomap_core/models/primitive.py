"""The learned bimanual primitive (the paper's P_fine) and its provenance."""

from __future__ import annotations

from enum import StrEnum
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel, VersionedFile
from binomap_core.models.geometry import ObjectGeometry
from binomap_core.models.pose import PoseTrajectory

Arm = Literal["left", "right"]
ARMS: tuple[Arm, Arm] = ("left", "right")


def other_arm(arm: Arm) -> Arm:
    """The arm that is not ``arm``."""
    return "right" if arm == "left" else "left"


HyperValue = float | int | str | bool


class SkillCategory(StrEnum):
    """The paper's three skill categories (Sec. III-A)."""

    SINGLE_ARM = "single_arm"
    PRIMARY_SUPPORT = "primary_support"
    COOPERATIVE = "cooperative"


class ContactAdjustmentStep(FrozenModel):
    """One iteration k of Eq. 4: target distance d_k [m], scale s_k [-] and the verifier's verdict."""

    k: int = Field(ge=1)
    distance_m: float = Field(allow_inf_nan=False)
    scale: float = Field(gt=0.0, allow_inf_nan=False)
    success: bool
    reason: str = ""


class Provenance(FrozenModel):
    """Where a primitive came from: the demo, the settings of each stage, the adjustment history."""

    demo: str | None = None
    stage_settings: dict[str, dict[str, HyperValue]] = Field(default_factory=dict)
    contact_adjustment: list[ContactAdjustmentStep] = Field(default_factory=list)
    binomap_version: str = ""


class BimanualPrimitive(VersionedFile):
    """Left and right end-effector trajectories on one timeline, in the object-centred task frame.

    The task frame's origin is the base object's centroid projected onto the table; x points away
    from the demonstrator, y to the left, z up (REP-103). Positions are TCP (contact point)
    positions [m]; orientations are Algorithm 1's hand frame [v_x v_y v_z] as xyzw quaternions.
    """

    KIND = "primitive"
    SCHEMA_VERSION = 1

    skill: str = Field(min_length=1)
    category: SkillCategory
    primary_arm: Arm | None = None
    left: PoseTrajectory
    right: PoseTrajectory
    base_object: ObjectGeometry
    base_cloud: FloatArray | None = None
    hyperparameters: dict[str, HyperValue] = Field(default_factory=dict)
    provenance: Provenance = Field(default_factory=Provenance)

    @field_validator("base_cloud")
    @classmethod
    def _cloud_shape(cls, v: np.ndarray | None) -> np.ndarray | None:
        if v is not None:
            require_shape(v, (None, 3), "base_cloud")
        return v

    @model_validator(mode="after")
    def _one_timeline(self) -> BimanualPrimitive:
        if not np.array_equal(self.left.times, self.right.times):
            raise ValueError("left.times and right.times must be identical: both arms share one timeline")
        if self.category is not SkillCategory.COOPERATIVE and self.primary_arm is None:
            raise ValueError(f"a {self.category.value} skill needs primary_arm ('left' or 'right')")
        return self

    @property
    def times(self) -> np.ndarray:
        """The shared timeline (T,) [s]."""
        return self.left.times

    def arm(self, name: Arm) -> PoseTrajectory:
        """The trajectory of arm ``name``."""
        return self.left if name == "left" else self.right

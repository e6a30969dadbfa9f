"""Data models (pydantic v2, frozen, validated). Units: SI; quaternions xyzw."""

from binomap_core.models.base import FrozenModel, VersionedFile
from binomap_core.models.geometry import ObjectGeometry
from binomap_core.models.joints import ArmJoints, JointTrajectory
from binomap_core.models.pose import Pose, PoseTrajectory
from binomap_core.models.primitive import (
    ARMS,
    Arm,
    BimanualPrimitive,
    ContactAdjustmentStep,
    Provenance,
    SkillCategory,
    other_arm,
)

__all__ = [
    "ARMS",
    "Arm",
    "ArmJoints",
    "BimanualPrimitive",
    "ContactAdjustmentStep",
    "FrozenModel",
    "JointTrajectory",
    "ObjectGeometry",
    "Pose",
    "PoseTrajectory",
    "Provenance",
    "SkillCategory",
    "VersionedFile",
    "other_arm",
]

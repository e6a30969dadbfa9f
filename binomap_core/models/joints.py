"""Joint-space trajectories for both arms on one timeline."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel, VersionedFile


class ArmJoints(FrozenModel):
    """One arm's joint samples.

    Fields:
        joint_names: the n joint names, in column order.
        positions: (T,n) [rad or m].
        velocities: (T,n) [rad/s or m/s].
        accelerations: (T,n) [rad/s^2 or m/s^2].
    """

    joint_names: list[str] = Field(min_length=1)
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray

    @field_validator("positions", "velocities", "accelerations")
    @classmethod
    def _matrix(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None, None), "joint samples")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> ArmJoints:
        shape = (len(self.positions), len(self.joint_names))
        for name in ("positions", "velocities", "accelerations"):
            if getattr(self, name).shape != shape:
                raise ValueError(
                    f"{name} must have shape (T, {shape[1]}) = {shape}, got {getattr(self, name).shape}"
                )
        return self


class JointTrajectory(VersionedFile):
    """Both arms' joint trajectories sampled on the same strictly increasing ``times`` (T,) [s]."""

    KIND = "joint_trajectory"
    SCHEMA_VERSION = 1

    times: FloatArray
    arms: dict[str, ArmJoints] = Field(min_length=1)
    robot: str = ""

    @field_validator("times")
    @classmethod
    def _increasing(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None,), "times")
        bad = np.flatnonzero(np.diff(v) <= 0.0)
        if bad.size:
            raise ValueError(f"index {int(bad[0]) + 1}: times must be strictly increasing")
        return v

    @model_validator(mode="after")
    def _same_timeline(self) -> JointTrajectory:
        for name, arm in self.arms.items():
            if len(arm.positions) != len(self.times):
                raise ValueError(
                    f"arm '{name}' has {len(arm.positions)} samples but times has {len(self.times)}: "
                    "both arms share the same timestamps"
                )
        return self

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.times[-1] - self.times[0]) if len(self.times) else 0.0

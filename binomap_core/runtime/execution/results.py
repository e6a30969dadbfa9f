"""The result of one rollout."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation


@dataclass(frozen=True)
class ObjectPose:
    """A body's link-frame pose in the physics world: ``position`` [m] and ``quaternion`` (xyzw)."""

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]

    @classmethod
    def from_matrix(cls, T: np.ndarray) -> ObjectPose:
        """From a 4x4 link pose [m]."""
        q = Rotation.from_matrix(T[:3, :3]).as_quat()
        p = T[:3, 3]
        return cls(
            (float(p[0]), float(p[1]), float(p[2])), (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
        )

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form."""
        return {"position": list(self.position), "quaternion": list(self.quaternion)}


@dataclass(frozen=True)
class TrialResult:
    """One trial.

    Fields:
        seed: the trial's seed.
        placement: x, y [m] and yaw [rad] of the object relative to the task-frame origin.
        size: the object's size parameters [m].
        success: the settled state met the task pair's predicate.
        failure_reason: a short reason ("" on success).
        wall_s: wall time of the trial (scene, planning, execution, settling) [s].
        initial_object_pose: link pose in the physics world before the motion [m, xyzw].
        final_object_pose: link pose after settling [m, xyzw].
        peak_force_n: largest object-arm contact force [N].
    """

    seed: int
    placement: dict[str, float]
    size: dict[str, float]
    success: bool
    failure_reason: str
    wall_s: float
    initial_object_pose: ObjectPose
    final_object_pose: ObjectPose
    peak_force_n: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form with the keys of ``binomap bench``'s ``per_trial``."""
        return {
            "seed": self.seed,
            "placement": dict(self.placement),
            "size": dict(self.size),
            "success": self.success,
            "failure_reason": self.failure_reason,
            "wall_s": self.wall_s,
            "initial_object_pose": self.initial_object_pose.to_dict(),
            "final_object_pose": self.final_object_pose.to_dict(),
            "peak_force_n": self.peak_force_n,
        }

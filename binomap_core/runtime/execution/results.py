"""The result of one rollout."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from binomap_core.models.outcome import Evidence, Outcome
from binomap_core.verifiers import Verdict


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
        verdict: the judgement: the task pair's predicate on the settled state, or why no motion
            ran (a refused plan, a failed perception).
        wall_s: wall time of the trial (scene, planning, execution, settling) [s].
        initial_object_pose: link pose in the physics world before the motion [m, xyzw].
        final_object_pose: link pose after settling [m, xyzw].
        peak_force_n: largest object-arm contact force [N].
    """

    seed: int
    placement: dict[str, float]
    size: dict[str, float]
    verdict: Verdict
    wall_s: float
    initial_object_pose: ObjectPose
    final_object_pose: ObjectPose
    peak_force_n: float = 0.0

    @property
    def success(self) -> bool:
        """The trial succeeded."""
        return self.verdict.success

    @property
    def outcome(self) -> Outcome:
        """How the trial ended."""
        return self.verdict.outcome

    @property
    def evidence(self) -> Evidence:
        """The measured values behind :attr:`outcome`."""
        return self.verdict.evidence

    @property
    def failure_reason(self) -> str:
        """Why the trial failed, in words ("" on success)."""
        return "" if self.verdict.success else self.verdict.reason

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form with the keys of ``binomap bench``'s ``per_trial``: ``outcome`` is the
        :class:`Outcome`'s value and ``evidence`` holds the fields that apply."""
        return {
            "seed": self.seed,
            "placement": dict(self.placement),
            "size": dict(self.size),
            "success": self.success,
            "outcome": self.outcome.value,
            "evidence": self.evidence.to_dict(),
            "failure_reason": self.failure_reason,
            "wall_s": self.wall_s,
            "initial_object_pose": self.initial_object_pose.to_dict(),
            "final_object_pose": self.final_object_pose.to_dict(),
            "peak_force_n": self.peak_force_n,
        }


def outcome_of(trial: Mapping[str, Any]) -> Outcome:
    """The outcome of a per-trial entry of a bench or nominal JSON result. Entries written before
    outcomes were typed have no ``outcome``: their ``success`` and ``failure_reason`` name it
    (:meth:`Outcome.from_reason`)."""
    if "outcome" in trial:
        return Outcome(trial["outcome"])
    return Outcome.from_reason(bool(trial["success"]), str(trial["failure_reason"]))

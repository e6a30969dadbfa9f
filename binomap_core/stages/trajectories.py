"""The files stages 1 and 2 write: the coarse trajectory (stage 1) and the refined one (stage 2).

Both are expressed in the demo's world frame, which is the object-centred task frame of
:class:`~binomap_core.models.BimanualPrimitive` (x away from the demonstrator, y to the left, z up).
Positions are in metres, quaternions xyzw, times in seconds.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.models import (
    ARMS,
    Arm,
    BimanualPrimitive,
    ObjectGeometry,
    Pose,
    PoseTrajectory,
    Provenance,
    SkillCategory,
)
from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import VersionedFile
from binomap_core.models.primitive import HyperValue


def _check_cloud(v: np.ndarray | None) -> np.ndarray | None:
    if v is not None:
        require_shape(v, (None, 3), "object_cloud")
    return v


class CoarseTrajectory(VersionedFile):
    """Stage 1's output, the paper's P_coarse: per-arm poses at the valid frames of ``[t_s, t_e]``.

    Fields:
        source: where it came from (``demo:<folder>`` or ``csv:<file>``).
        skill: the skill demonstrated, if known.
        tracked_point: ``contact`` (thumb/index midpoint) or ``wrist`` (real CSV clips).
        fps: the frame rate of the recording [Hz].
        frame_times: (T,) times of every frame in the window, valid or not [s].
        left, right: the arm's poses at its valid frames only (``None``: arm absent).
        left_valid, right_valid: (T,) per-frame validity, True where the arm has a pose.
        t_s, t_e: the window's first and last frame times [s].
        object_cloud: (N,3) the base object's point cloud o_base [m], if perceived.
        rejections: counts of rejected samples by reason (``left.depth``, ``right.orientation_jump``...).
        relabelled: hand samples whose tracker handedness disagreed with the continuity assignment.
    """

    KIND = "coarse_trajectory"
    SCHEMA_VERSION = 1

    source: str = ""
    skill: str | None = None
    tracked_point: str = "contact"
    fps: float = Field(gt=0.0, allow_inf_nan=False)
    frame_times: FloatArray
    left: PoseTrajectory | None = None
    right: PoseTrajectory | None = None
    left_valid: list[bool]
    right_valid: list[bool]
    t_s: float = Field(allow_inf_nan=False)
    t_e: float = Field(allow_inf_nan=False)
    object_cloud: FloatArray | None = None
    rejections: dict[str, int] = Field(default_factory=dict)
    relabelled: int = Field(default=0, ge=0)

    @field_validator("object_cloud")
    @classmethod
    def _cloud(cls, v: np.ndarray | None) -> np.ndarray | None:
        return _check_cloud(v)

    @field_validator("frame_times")
    @classmethod
    def _times(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (None,), "frame_times")
        if np.any(np.diff(v) <= 0.0):
            raise ValueError("frame_times must be strictly increasing")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> CoarseTrajectory:
        if self.left is None and self.right is None:
            raise ValueError("at least one arm must have a trajectory")
        if self.t_s >= self.t_e:
            raise ValueError(f"t_s ({self.t_s}) must be before t_e ({self.t_e})")
        for arm in ARMS:
            valid = np.asarray(getattr(self, f"{arm}_valid"), dtype=bool)
            traj: PoseTrajectory | None = getattr(self, arm)
            if len(valid) != len(self.frame_times):
                raise ValueError(f"{arm}_valid has {len(valid)} entries, frame_times {len(self.frame_times)}")
            count = 0 if traj is None else len(traj)
            if int(valid.sum()) != count:
                raise ValueError(f"{arm}_valid marks {int(valid.sum())} frames but {arm} has {count} poses")
            if traj is not None and not np.array_equal(traj.times, self.frame_times[valid]):
                raise ValueError(f"{arm}.times must be the frame_times of the frames {arm}_valid marks")
        return self

    def arm(self, name: Arm) -> PoseTrajectory | None:
        """The trajectory of arm ``name`` (``None`` if absent)."""
        return self.left if name == "left" else self.right

    def arms(self) -> list[Arm]:
        """The arms present, in ``ARMS`` order."""
        return [a for a in ARMS if self.arm(a) is not None]


class RefinedTrajectory(VersionedFile):
    """Stage 2's smoothed trajectory: every present arm sampled on ONE uniform timeline.

    Fields:
        times: (T,) uniform, strictly increasing [s].
        left, right: the arm's refined poses on ``times`` (``None``: arm absent).
        source: the coarse trajectory's source.
        skill: the skill, if known.
        object_cloud: (N,3) o_base [m], carried over from the coarse trajectory.
        settings: the refine settings used (for provenance).
    """

    KIND = "refined_trajectory"
    SCHEMA_VERSION = 1

    times: FloatArray
    left: PoseTrajectory | None = None
    right: PoseTrajectory | None = None
    source: str = ""
    skill: str | None = None
    object_cloud: FloatArray | None = None
    settings: dict[str, HyperValue] = Field(default_factory=dict)

    @field_validator("object_cloud")
    @classmethod
    def _cloud(cls, v: np.ndarray | None) -> np.ndarray | None:
        return _check_cloud(v)

    @model_validator(mode="after")
    def _one_timeline(self) -> RefinedTrajectory:
        if self.left is None and self.right is None:
            raise ValueError("at least one arm must have a trajectory")
        for arm in ARMS:
            traj: PoseTrajectory | None = getattr(self, arm)
            if traj is not None and not np.array_equal(traj.times, self.times):
                raise ValueError(f"{arm}.times must equal times: both arms share one timeline")
        return self

    def arm(self, name: Arm) -> PoseTrajectory | None:
        """The trajectory of arm ``name`` (``None`` if absent)."""
        return self.left if name == "left" else self.right

    def arms(self) -> list[Arm]:
        """The arms present, in ``ARMS`` order."""
        return [a for a in ARMS if self.arm(a) is not None]

    def to_primitive(
        self,
        *,
        skill: str,
        category: SkillCategory,
        base_object: ObjectGeometry,
        primary_arm: Arm | None = None,
        idle_pose: Pose | None = None,
        provenance: Provenance | None = None,
    ) -> BimanualPrimitive:
        """The instance-level primitive of these trajectories (before contact adjustment).

        Args:
            skill: the skill name.
            category: the skill category.
            base_object: the base object's geometry.
            primary_arm: the primary arm (required unless cooperative).
            idle_pose: the pose [m, xyzw] held by an absent arm for a single-arm skill.
            provenance: provenance to carry (the demo, the stage settings).

        Raises:
            ValueError: an arm is absent and no ``idle_pose`` is given.
        """
        arms: dict[str, PoseTrajectory] = {}
        for arm in ARMS:
            traj = self.arm(arm)
            if traj is None:
                if idle_pose is None:
                    raise ValueError(f"the {arm} arm is absent: give idle_pose for it")
                n = len(self.times)
                traj = PoseTrajectory(
                    times=self.times,
                    positions=np.tile(idle_pose.position, (n, 1)),
                    quaternions=np.tile(idle_pose.quaternion, (n, 1)),
                )
            arms[arm] = traj
        return BimanualPrimitive(
            skill=skill,
            category=category,
            primary_arm=primary_arm,
            left=arms["left"],
            right=arms["right"],
            base_object=base_object,
            base_cloud=self.object_cloud,
            hyperparameters=dict(self.settings),
            provenance=provenance or Provenance(demo=self.source or None),
        )

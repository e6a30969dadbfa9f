"""The models of a demonstration folder: ``demo.json`` and the per-frame hand joints.

A folder holds ``demo.json`` (:class:`DemoMeta`), ``frames/rgb_XXXX.png`` (8-bit colour),
``frames/depth_XXXX.png`` (16-bit, depth along the optical axis in ``depth_unit_m``, 0 = no
reading) and the hand joints file (:class:`HandKeypoints`, JSON or NPZ): what a recording holds.
A synthetic demo's truth (the object's size, placement and masks) is kept apart, in its ground
truth (:mod:`binomap_core.demo.ground_truth`). See ``docs/demo-format.md``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel, VersionedFile

N_JOINTS = 21
"""Joints per hand, OpenPose/MediaPipe order (wrist 0, thumb tip 4, index tip 8, ring tip 16)."""

Handedness = Literal["left", "right"]
_BOTH_HANDS: tuple[Handedness, Handedness] = ("left", "right")


class Intrinsics(FrozenModel):
    """Pinhole intrinsics: focal lengths and principal point [px], image size [px]."""

    fx: float = Field(gt=0.0, allow_inf_nan=False)
    fy: float = Field(gt=0.0, allow_inf_nan=False)
    cx: float = Field(allow_inf_nan=False)
    cy: float = Field(allow_inf_nan=False)
    width: int = Field(gt=0)
    height: int = Field(gt=0)

    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K [px]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


class Camera(FrozenModel):
    """The demo camera: intrinsics and ``camera_to_world`` (4x4 rigid, camera -> task frame [m])."""

    intrinsics: Intrinsics
    camera_to_world: FloatArray

    @field_validator("camera_to_world")
    @classmethod
    def _rigid(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (4, 4), "camera_to_world")
        rot = v[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-5) or np.linalg.det(rot) < 0.0:
            raise ValueError("camera_to_world[:3,:3] must be a rotation matrix")
        if not np.allclose(v[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError("camera_to_world's last row must be [0, 0, 0, 1]")
        return v


class ObjectPlacement(FrozenModel):
    """Where an object stands on the table: ``x``, ``y`` [m] of its body origin and ``yaw`` [rad],
    in the task frame."""

    x: float = Field(allow_inf_nan=False)
    y: float = Field(allow_inf_nan=False)
    yaw: float = Field(default=0.0, allow_inf_nan=False)


class DemoMeta(VersionedFile):
    """``demo.json``: what was demonstrated and how it was recorded.

    Fields:
        skill: the skill demonstrated (a registered skill name).
        object_query: the text query naming the manipulated object (for perception).
        fps: frame rate [Hz].
        n_frames: number of frames; frame i is at time i / fps [s].
        camera: intrinsics and extrinsics.
        depth_unit_m: one depth PNG unit [m] (0.001: millimetres).
        hands_file: the hand joints file beside ``demo.json`` (``.json`` or ``.npz``).
        tracker: the hand tracker plugin that reads ``hands_file``.
        active_hands: the hands the skill uses; both for a bimanual skill.
        t_s, t_e: optional first and last contact frame [frame index], inclusive (annotated).
        ground_truth_file: a synthetic demo's ground truth, for measurement only; learning never
            reads it.
        object_category: the manipulated object's category, if known (a registered category name).

    Version 1 also carried the synthetic object's size, placement and masks; it is refused with
    a message to re-synthesise the demo.
    """

    KIND = "demo"
    SCHEMA_VERSION = 2

    skill: str = Field(min_length=1)
    object_query: str = Field(min_length=1)
    fps: float = Field(gt=0.0, allow_inf_nan=False)
    n_frames: int = Field(ge=2)
    camera: Camera
    depth_unit_m: float = Field(default=0.001, gt=0.0, allow_inf_nan=False)
    hands_file: str = "hands.json"
    tracker: str = "keypoints"
    active_hands: list[Handedness] = Field(default_factory=lambda: list(_BOTH_HANDS), min_length=1)
    t_s: int | None = Field(default=None, ge=0)
    t_e: int | None = Field(default=None, ge=0)
    ground_truth_file: str | None = None
    object_category: str | None = None

    @model_validator(mode="before")
    @classmethod
    def _not_version_1(cls, data: object) -> object:
        if isinstance(data, dict) and data.get("schema_version") == 1:
            raise ValueError(
                "schema_version 1 carried a synthetic demo's ground truth "
                "(object_size, object_placement, masks) that learning must not read: re-synthesise it "
                "with binomap demo synth (a recorded demo: drop those fields and has_masks, and set "
                "schema_version to 2)"
            )
        return data

    @field_validator("active_hands")
    @classmethod
    def _unique(cls, v: list[Handedness]) -> list[Handedness]:
        if len(set(v)) != len(v):
            raise ValueError("active_hands must not repeat a hand")
        return v

    @model_validator(mode="after")
    def _window(self) -> DemoMeta:
        if self.t_s is not None and self.t_e is not None and self.t_s >= self.t_e:
            raise ValueError(f"t_s ({self.t_s}) must be less than t_e ({self.t_e})")
        for name in ("t_s", "t_e"):
            value = getattr(self, name)
            if value is not None and value >= self.n_frames:
                raise ValueError(f"{name} ({value}) must be a frame index below n_frames ({self.n_frames})")
        return self

    @property
    def bimanual(self) -> bool:
        """True when the skill uses both hands."""
        return len(self.active_hands) == 2

    def frame_times(self) -> np.ndarray:
        """(n_frames,) frame times [s]."""
        return np.arange(self.n_frames) / self.fps


class HandObservation(FrozenModel):
    """One detected hand in one frame.

    Fields:
        handedness: the tracker's label (unreliable; stage 1 assigns hands by continuity).
        confidence: detection confidence in [0, 1]; 0 marks an invalid detection.
        joints_2d: (21,2) pixel coordinates (u right, v down) [px].
        joints_3d: (21,3) camera-frame joints (x right, y down, z forward) [m or non-metric].
    """

    handedness: Handedness
    confidence: float = Field(ge=0.0, le=1.0, allow_inf_nan=False)
    joints_2d: FloatArray
    joints_3d: FloatArray

    @field_validator("joints_2d")
    @classmethod
    def _shape_2d(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (N_JOINTS, 2), "joints_2d")
        return v

    @field_validator("joints_3d")
    @classmethod
    def _shape_3d(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (N_JOINTS, 3), "joints_3d")
        return v


class HandKeypoints(VersionedFile):
    """Per-frame detected hands: ``frames[i]`` lists the hands detected in frame i (0 to 2 or more)."""

    KIND = "hand_keypoints"
    SCHEMA_VERSION = 1

    frames: list[list[HandObservation]]

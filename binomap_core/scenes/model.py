"""The scene file: robot, table, objects with their initial state and pose, placement region
(:class:`~binomap_core.scenes.region.PlacementRegion`), physics settings and cameras. Loaded from YAML with errors that name the file, field and line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, field_validator, model_validator

from binomap_core.io import load_model
from binomap_core.models.arrays import FloatArray, require_shape
from binomap_core.models.base import FrozenModel, VersionedFile
from binomap_core.objects.category import ObjectState
from binomap_core.scenes.region import PlacementRegion
from binomap_core.sensing.camera import CameraSpec, default_cameras


class TableSpec(FrozenModel):
    """A static box table: ``size_m`` (x, y, thickness) [m], top height [m], centre (x, y) [m]."""

    size_m: FloatArray = Field(default_factory=lambda: np.array([0.8, 1.2, 0.04]))
    top_height_m: float = Field(default=0.75, ge=0.0, allow_inf_nan=False)
    centre_xy_m: FloatArray = Field(default_factory=lambda: np.array([0.55, 0.0]))
    lateral_friction: float = Field(default=0.5, ge=0.0, allow_inf_nan=False)

    @field_validator("size_m")
    @classmethod
    def _size(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (3,), "size_m")
        if (v <= 0).any():
            raise ValueError("table sizes must be positive")
        return v

    @field_validator("centre_xy_m")
    @classmethod
    def _xy(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (2,), "centre_xy_m")
        return v


class PhysicsSettings(FrozenModel):
    """A world's physics: timestep [s], constraint-solver iterations [-] and gravity along z
    [m/s^2] (negative: down). The one model of these settings: scene files, task pairs and the
    execution backend all hold one. Pivoting needs 240 Hz with 50 iterations or better
    (DESIGN.md)."""

    timestep_s: float = Field(default=1.0 / 240.0, gt=0.0, le=0.05)
    solver_iterations: int = Field(default=50, ge=1, le=1000)
    gravity_m_s2: float = Field(default=-9.81, allow_inf_nan=False)


class SceneObject(FrozenModel):
    """One object: a unique ``name``, its ``category``, an instance name or explicit ``size`` [m],
    the initial ``state``, the position on the table (x, y) [m] and yaw [rad], an optional
    material overriding the category's, and an optional ``placement_region`` of its own: where a
    seeded placement (``binomap run --seed K``) draws this object instead of the scene's region
    (the clearance between objects stays the scene region's)."""

    name: str = Field(min_length=1)
    category: str = Field(min_length=1)
    size: str | dict[str, float] = "base"
    state: ObjectState = "upright"
    position_xy_m: FloatArray
    yaw_rad: float = Field(default=0.0, allow_inf_nan=False)
    material: str | None = None
    placement_region: PlacementRegion | None = None

    @field_validator("position_xy_m")
    @classmethod
    def _xy(cls, v: np.ndarray) -> np.ndarray:
        require_shape(v, (2,), "position_xy_m")
        return v


class SceneFile(VersionedFile):
    """A scene (file kind ``scene``). Cameras default to the front-left / front-right pair aimed at
    the placement region's centre."""

    KIND = "scene"
    SCHEMA_VERSION = 1

    name: str = Field(min_length=1)
    robot: str = Field(min_length=1)
    table: TableSpec = Field(default_factory=TableSpec)
    objects: list[SceneObject] = Field(default_factory=list)
    placement_region: PlacementRegion
    physics: PhysicsSettings = Field(default_factory=PhysicsSettings)
    cameras: list[CameraSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _unique_names(self) -> SceneFile:
        names = [o.name for o in self.objects]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"object names must be unique: {', '.join(dup)}")
        cams = [c.name for c in self.cameras]
        if len(set(cams)) != len(cams):
            raise ValueError("camera names must be unique")
        return self

    def task_frame(self) -> np.ndarray:
        """The scene's task frame (4x4, in the scene's world) [m]: the placement region's centre on
        the table top, world axes (the frame of the task pairs' poses)."""
        T = np.eye(4)
        T[:2, 3] = self.placement_region.centre_xy
        T[2, 3] = self.table.top_height_m
        return T

    def resolved_cameras(self) -> list[CameraSpec]:
        """The scene's cameras, or the default pair aimed at the region centre, 5 cm above the table."""
        if self.cameras:
            return list(self.cameras)
        cx, cy = self.placement_region.centre_xy
        return list(default_cameras((float(cx), float(cy), self.table.top_height_m + 0.05)))


def load_scene(path: str | Path) -> SceneFile:
    """Load and validate a scene YAML/JSON file.

    Raises:
        InputError: naming the file, the field and (for YAML) the line.
    """
    return load_model(SceneFile, path)

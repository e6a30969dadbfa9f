"""Measuring an object instance without a robot: a minimal PyBullet world (a table and the object),
the default camera pair, a perception backend and :func:`measure_geometry`.

This is what ``binomap objects measure`` runs and what the accuracy tests check.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import numpy as np
import pybullet as p
from scipy.spatial.transform import Rotation

from binomap_core.geometry.cloud import measure_geometry
from binomap_core.models import ObjectGeometry, Pose
from binomap_core.objects import ObjectCategory, SpawnedObject, get_category, link_pose
from binomap_core.perception import PerceptionRequest, get_backend
from binomap_core.scenes.model import PhysicsSettings, TableSpec
from binomap_core.scenes.predicates import settle
from binomap_core.scenes.world import apply_physics, spawn_table
from binomap_core.sensing import CameraSpec, DepthNoise, default_cameras, render_all
from binomap_core.sensing.camera import DEFAULT_DISTANCE_M

INTER_ARM_DIRECTION = np.array([0.0, 1.0, 0.0])
"""The task frame's y axis: the arms sit on +-y [-]."""


class TableWorld:
    """A headless PyBullet client holding a default table, for spawning and seeing objects.

    Use as a context manager; the client disconnects on exit.
    """

    def __init__(self, table: TableSpec | None = None, physics: PhysicsSettings | None = None) -> None:
        self.table = table or TableSpec()
        self.physics = physics or PhysicsSettings()
        self.client_id = p.connect(p.DIRECT)
        apply_physics(self.client_id, self.physics)
        self.table_id = spawn_table(self.client_id, self.table)

    def __enter__(self) -> TableWorld:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def close(self) -> None:
        """Disconnect the client."""
        if p.isConnected(self.client_id):
            p.disconnect(self.client_id)

    def spawn(
        self,
        category: ObjectCategory,
        size: Mapping[str, float],
        xy: tuple[float, float] | None = None,
        yaw_rad: float = 0.0,
        state: str = "upright",
    ) -> SpawnedObject:
        """Spawn an instance resting on the table at ``xy`` [m] (default: the table centre), ``yaw_rad`` [rad]."""
        x, y = xy if xy is not None else (float(self.table.centre_xy_m[0]), float(self.table.centre_xy_m[1]))
        pose = Pose(
            position=[x, y, self.table.top_height_m], quaternion=Rotation.from_euler("z", yaw_rad).as_quat()
        )
        return category.spawn_object(self.client_id, dict(size), pose, state=state)

    def settle(self, spawned: SpawnedObject) -> None:
        """Let the object (and companions) come to rest (at most 3 s simulated)."""
        settle(self.client_id, [spawned.body_id, *spawned.companion_ids], self.physics.timestep_s, 0.25, 3.0)

    def cameras_for(
        self, category: ObjectCategory, size: Mapping[str, float], xy: tuple[float, float] | None = None
    ) -> tuple[CameraSpec, CameraSpec]:
        """The default camera pair aimed at the object's mid-height, backed off for large objects so
        that the whole object stays in view."""
        x, y = xy if xy is not None else (float(self.table.centre_xy_m[0]), float(self.table.centre_xy_m[1]))
        distance = max(DEFAULT_DISTANCE_M, 3.0 * category.view_radius(dict(size)))
        return default_cameras((x, y, self.table.top_height_m + 0.5 * category.height(dict(size))), distance)

    def object_cloud(
        self,
        body_id: int,
        cameras: tuple[CameraSpec, ...],
        noise: DepthNoise | None = None,
        seed: int = 0,
        backend: str = "sim",
    ) -> np.ndarray:
        """Render the cameras and return the perceived world cloud (N,3) [m] of ``body_id``."""
        frames = render_all(self.client_id, cameras, noise, seed)
        request = PerceptionRequest(
            frames,
            str(body_id),
            labels={str(body_id): body_id},
            table_height_m=self.table.top_height_m,
            denoise=noise is not None,
        )
        return get_backend(backend).perceive(request).cloud


@dataclass(frozen=True)
class GeometryValues:
    """Characteristic dimension [m], extents (3,) [m] and centroid (3,) in the world [m]."""

    characteristic_dimension_m: float
    extents_m: np.ndarray
    centroid_m: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready values."""
        return {
            "characteristic_dimension_m": self.characteristic_dimension_m,
            "extents_m": [float(v) for v in self.extents_m],
            "centroid_m": [float(v) for v in self.centroid_m],
        }


@dataclass(frozen=True)
class MeasureReport:
    """True against measured geometry of one instance, and the errors (measured - true, norm) [m]."""

    category: str
    size_name: str
    size: dict[str, float]
    noise: bool
    slice_height_m: float
    true: GeometryValues
    measured: GeometryValues
    geometry: ObjectGeometry

    @property
    def characteristic_dimension_error_m(self) -> float:
        """measured - true characteristic dimension [m]."""
        return self.measured.characteristic_dimension_m - self.true.characteristic_dimension_m

    @property
    def centroid_error_m(self) -> float:
        """Distance between the measured and true centroid [m]."""
        return float(np.linalg.norm(self.measured.centroid_m - self.true.centroid_m))

    def as_dict(self) -> dict[str, Any]:
        """The JSON of ``binomap objects measure``."""
        return {
            "category": self.category,
            "size": self.size_name,
            "size_parameters_m": self.size,
            "noise": self.noise,
            "slice_height_m": self.slice_height_m,
            "true": self.true.as_dict(),
            "measured": self.measured.as_dict(),
            "error": {
                "characteristic_dimension_m": self.characteristic_dimension_error_m,
                "centroid_m": self.centroid_error_m,
            },
        }


def measure_instance(
    category_name: str,
    size: str | Mapping[str, float] = "base",
    noise: bool = False,
    seed: int = 0,
    backend: str = "sim",
) -> MeasureReport:
    """Spawn an instance upright at yaw 0 on a table, let it settle, render the default cameras,
    segment it with ``backend`` and measure it on the slice at the category's contact height.

    The true values come from the generated geometry at the settled link pose.
    """
    category = get_category(category_name)
    resolved = category.resolve_size(size)
    with TableWorld() as world:
        spawned = world.spawn(category, resolved.size)
        world.settle(spawned)
        lo, hi = category.world_bounds(resolved.size, link_pose(world.client_id, spawned.body_id))
        cloud = world.object_cloud(
            spawned.body_id,
            world.cameras_for(category, resolved.size),
            DepthNoise() if noise else None,
            seed,
            backend,
        )
        table_z = world.table.top_height_m
    shift = np.array([0.0, 0.0, table_z])
    h = category.default_contact_height(resolved.size)
    geometry = measure_geometry(
        cloud - shift, INTER_ARM_DIRECTION, h, category=category.name, size=resolved.size
    )
    true = GeometryValues(category.characteristic_dimension(resolved.size), hi - lo, 0.5 * (lo + hi))
    measured = GeometryValues(
        geometry.characteristic_dimension_m,
        np.asarray(geometry.extents),
        np.asarray(geometry.centroid) + shift,
    )
    return MeasureReport(category.name, resolved.name, resolved.size, noise, h, true, measured, geometry)

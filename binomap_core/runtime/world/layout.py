"""What a World is built from: its physics, its objects placed in the task frame and its cameras,
taken from a scene file or given for one trial's object."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from binomap_core.errors import BinomapError, InputError
from binomap_core.nominal.model import TrialPlacement
from binomap_core.objects import get_category
from binomap_core.scenes.model import PhysicsSettings, SceneFile
from binomap_core.sensing import CameraExtrinsics, CameraSpec, default_cameras

CAMERA_TARGET_TASK_M = (0.0, 0.0, 0.05)
"""Where the default cameras look, in the task frame: 5 cm above the region's centre [m]."""


@dataclass(frozen=True)
class PlacedObject:
    """One object of a world.

    Fields:
        name: its unique name, which is also its contact label.
        category: the object category.
        size: the resolved size parameters [m].
        state: its initial state (one of the category states).
        placement: the footprint's centre and yaw in the task frame [m, rad].
        material: a material overriding the category's (``None``: the category's).
    """

    name: str
    category: str
    size: Mapping[str, float] = field(hash=False)
    state: str
    placement: TrialPlacement
    material: str | None = None


@dataclass(frozen=True)
class WorldLayout:
    """A world's physics, its objects in the task frame and its cameras (task frame [m])."""

    physics: PhysicsSettings
    objects: tuple[PlacedObject, ...]
    cameras: tuple[CameraSpec, ...]

    def __post_init__(self) -> None:
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise InputError(f"object names must be unique: {', '.join(names)}", field="objects")

    def object(self, name: str) -> PlacedObject:
        """The object ``name``.

        Raises:
            InputError: no such object (the message lists them).
        """
        for o in self.objects:
            if o.name == name:
                return o
        names = ", ".join(o.name for o in self.objects) or "none"
        raise InputError(f"the world has no object '{name}' (objects: {names})", field="objects")

    @classmethod
    def from_scene(cls, scene: SceneFile) -> WorldLayout:
        """The layout of ``scene``: each object placed relative to the placement region's centre
        (the task-frame origin), the cameras moved with that frame.

        Raises:
            InputError: an unknown category or an invalid size, naming the object's field.
        """
        centre = scene.placement_region.centre_xy
        objects = []
        for i, obj in enumerate(scene.objects):
            try:
                size = get_category(obj.category).resolve_size(obj.size).size
            except BinomapError as exc:
                raise InputError(str(exc), field=f"objects.{i}", index=i) from None
            offset = np.asarray(obj.position_xy_m) - centre
            placement = TrialPlacement(float(offset[0]), float(offset[1]), float(obj.yaw_rad))
            objects.append(PlacedObject(obj.name, obj.category, size, obj.state, placement, obj.material))
        origin = scene.task_frame()[:3, 3]
        cameras = tuple(_shifted(c, -origin) for c in scene.resolved_cameras())
        return cls(scene.physics, tuple(objects), cameras)

    @classmethod
    def single(cls, obj: PlacedObject, physics: PhysicsSettings) -> WorldLayout:
        """One object and the default camera pair aimed at the task-frame origin."""
        return cls(physics, (obj,), tuple(default_cameras(CAMERA_TARGET_TASK_M)))


def _shifted(camera: CameraSpec, offset: np.ndarray) -> CameraSpec:
    return moved_camera(camera, np.eye(3), offset)


def moved_camera(camera: CameraSpec, R: np.ndarray, t: np.ndarray) -> CameraSpec:
    """``camera`` moved by the rotation ``R`` (3x3) and then the translation ``t`` (3,) [m]."""
    ext = camera.extrinsics
    moved = CameraExtrinsics(eye=R @ ext.eye + t, target=R @ ext.target + t, up=R @ ext.up)
    return CameraSpec(name=camera.name, intrinsics=camera.intrinsics, extrinsics=moved)

"""Scenes: the YAML model, building one in PyBullet, placement sampling and state predicates."""

from binomap_core.scenes.model import (
    PhysicsSettings,
    PlacementRegion,
    SceneFile,
    SceneObject,
    TableSpec,
    load_scene,
)

__all__ = ["PhysicsSettings", "PlacementRegion", "SceneFile", "SceneObject", "TableSpec", "load_scene"]

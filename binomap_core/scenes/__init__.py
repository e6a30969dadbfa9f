"""Scenes: the YAML model, building one in PyBullet, placement sampling and state predicates."""

from binomap_core.scenes.model import PhysicsSettings, SceneFile, SceneObject, TableSpec, load_scene
from binomap_core.scenes.region import PlacementRegion, TrialPlacement

__all__ = [
    "PhysicsSettings",
    "PlacementRegion",
    "SceneFile",
    "SceneObject",
    "TableSpec",
    "TrialPlacement",
    "load_scene",
]

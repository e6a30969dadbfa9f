"""Category-level object library: materials, convex pieces, generated URDFs and the categories."""

from binomap_core.objects.category import (
    OBJECT_STATES,
    STATE_ROTATIONS,
    UP_AXIS,
    ObjectCategory,
    ObjectState,
    ResolvedSize,
    SpawnedObject,
    link_pose,
)
from binomap_core.objects.materials import MATERIALS, Material, get_material

__all__ = [
    "MATERIALS",
    "OBJECT_STATES",
    "STATE_ROTATIONS",
    "UP_AXIS",
    "Material",
    "ObjectCategory",
    "ObjectState",
    "ResolvedSize",
    "SpawnedObject",
    "get_category",
    "get_material",
    "link_pose",
]


def get_category(name: str) -> ObjectCategory:
    """The registered object category ``name`` (raises UnknownPluginError listing the others)."""
    from binomap_core import plugins

    category: ObjectCategory = plugins.get("object_category", name)
    return category

"""Category-level object library: materials, convex pieces, generated URDFs, the categories, their
size ranges and the held-out sizes drawn from them."""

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
from binomap_core.objects.held_out import (
    HELD_OUT_MIN_DISTANCE,
    NearestInstance,
    held_out_size,
    held_out_sizes,
    nearest_instance,
)
from binomap_core.objects.materials import MATERIALS, Material, get_material
from binomap_core.objects.ranges import SizeRange

__all__ = [
    "HELD_OUT_MIN_DISTANCE",
    "MATERIALS",
    "OBJECT_STATES",
    "STATE_ROTATIONS",
    "UP_AXIS",
    "Material",
    "NearestInstance",
    "ObjectCategory",
    "ObjectState",
    "ResolvedSize",
    "SizeRange",
    "SpawnedObject",
    "get_category",
    "get_material",
    "held_out_size",
    "held_out_sizes",
    "link_pose",
    "nearest_instance",
]


def get_category(name: str) -> ObjectCategory:
    """The registered object category ``name`` (raises UnknownPluginError listing the others)."""
    from binomap_core import plugins

    category: ObjectCategory = plugins.get("object_category", name)
    return category

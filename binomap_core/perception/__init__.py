"""Perception backends: (RGB-D frames, cameras, text query) -> object mask -> world-frame cloud."""

from binomap_core.perception.base import (
    PerceptionBackend,
    PerceptionRequest,
    PerceptionResult,
    RegionBox,
    cloud_from_masks,
)

__all__ = [
    "PerceptionBackend",
    "PerceptionRequest",
    "PerceptionResult",
    "RegionBox",
    "cloud_from_masks",
    "get_backend",
]


def get_backend(name: str) -> PerceptionBackend:
    """The registered perception backend ``name`` (raises UnknownPluginError listing the others)."""
    from binomap_core import plugins

    backend: PerceptionBackend = plugins.get("perception_backend", name)
    return backend

"""Grasp generation on a segmented object cloud: the plugin kind, its data and the built-in
``antipodal`` generator (see ``docs/grasping.md``)."""

from __future__ import annotations

from binomap_core.grasping.generator import GraspGenerator
from binomap_core.grasping.model import (
    Approach,
    GraspCandidate,
    GraspPair,
    GraspRequest,
    GraspSettings,
    GripperGeometry,
)

DEFAULT_GENERATOR = "antipodal"
"""The generator used when none is named."""


def get_generator(name: str = DEFAULT_GENERATOR) -> GraspGenerator:
    """The registered grasp generator ``name``.

    Raises:
        UnknownPluginError: no such generator (the message lists the registered ones).
    """
    from binomap_core import plugins

    generator: GraspGenerator = plugins.get("grasp_generator", name)
    return generator


__all__ = [
    "DEFAULT_GENERATOR",
    "Approach",
    "GraspCandidate",
    "GraspGenerator",
    "GraspPair",
    "GraspRequest",
    "GraspSettings",
    "GripperGeometry",
    "get_generator",
]

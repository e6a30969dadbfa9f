"""The built-in grasp generator, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_grasp_generators() -> list[Any]:
    """``antipodal`` (sampled antipodal grasps, no learned model; the default)."""
    from binomap_core.grasping.antipodal import AntipodalGenerator

    return [AntipodalGenerator()]

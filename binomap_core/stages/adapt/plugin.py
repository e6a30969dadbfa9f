"""Registers stage 3's built-in size, height and depth rules through the ``binomap`` plugin manager,
with the same hooks a third-party plugin uses to add its own."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_size_rules() -> list[Any]:
    """``primary_scale``, ``symmetric``, ``proportional``, ``approach_shift``, ``pivot_frame``."""
    from binomap_core.stages.adapt.size_rules import BUILTIN_SIZE_RULES

    return list(BUILTIN_SIZE_RULES)


@hookimpl
def binomap_height_rules() -> list[Any]:
    """``shift``, ``scale``, ``turned``."""
    from binomap_core.stages.adapt.following import BUILTIN_HEIGHT_RULES

    return list(BUILTIN_HEIGHT_RULES)


@hookimpl
def binomap_depth_rules() -> list[Any]:
    """``offset``, ``scale``."""
    from binomap_core.stages.adapt.following import BUILTIN_DEPTH_RULES

    return list(BUILTIN_DEPTH_RULES)

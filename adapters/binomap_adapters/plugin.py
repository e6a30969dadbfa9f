"""The built-in robot plugin: registers ``dual_panda`` and ``dual_xarm6``."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_robots() -> list[Any]:
    """The two built-in dual-arm embodiments."""
    from binomap_adapters.robots import DualPanda, DualXarm6

    return [DualPanda(), DualXarm6()]

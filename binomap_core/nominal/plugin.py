"""The built-in nominal motions, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_nominal_motions() -> list[Any]:
    """One nominal motion per built-in task pair."""
    from binomap_core.nominal.library import nominal_motions

    return list(nominal_motions())

"""The built-in hand tracker plugin, registered through the same manager as any other."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_hand_trackers() -> list[Any]:
    """The ``keypoints`` tracker: precomputed joints from a JSON or NPZ file."""
    from binomap_core.demo.trackers import KeypointsTracker

    return [KeypointsTracker()]

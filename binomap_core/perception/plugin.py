"""The built-in perception backends, registered through the ``binomap`` plugin manager."""

from __future__ import annotations

from typing import Any

from binomap_core.plugins import hookimpl


@hookimpl
def binomap_perception_backends() -> list[Any]:
    """``sim`` (simulator segmentation, the default), ``geometric`` and ``vlm``."""
    from binomap_core.perception.geometric import GeometricBackend
    from binomap_core.perception.sim import SimBackend
    from binomap_core.perception.vlm import VlmBackend

    return [SimBackend(), GeometricBackend(), VlmBackend()]

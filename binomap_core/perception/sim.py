"""The ``sim`` backend: the simulator's segmentation, the default in simulation."""

from __future__ import annotations

from binomap_core.errors import PerceptionError
from binomap_core.perception.base import (
    PerceptionBackend,
    PerceptionRequest,
    PerceptionResult,
    cloud_from_masks,
)


class SimBackend(PerceptionBackend):
    """Masks from PyBullet's segmentation. The query is an object name in ``request.labels`` or a
    body id written as digits."""

    name = "sim"

    def perceive(self, request: PerceptionRequest) -> PerceptionResult:
        """The pixels whose segmentation is the queried body."""
        if request.query in request.labels:
            body = request.labels[request.query]
        elif request.query.isdigit():
            body = int(request.query)
        else:
            known = ", ".join(sorted(request.labels)) or "none"
            raise PerceptionError(f"query '{request.query}' (sim): no such object (known objects: {known})")
        masks = request.unoccluded([f.segmentation == body for f in request.frames])
        return cloud_from_masks(request.frames, masks, request.query, self.name, request.denoise)

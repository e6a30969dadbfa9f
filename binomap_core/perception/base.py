"""What every perception backend takes and returns, and the mask -> cloud mapping they share."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from binomap_core.errors import ConfigError, PerceptionError
from binomap_core.geometry.cloud import MIN_POINTS
from binomap_core.sensing import RGBDFrame, back_project, masked_median

MEDIAN_WINDOW = 5
"""Window of the masked depth median applied before back-projection when denoising [px]."""


@dataclass(frozen=True)
class RegionBox:
    """A named region of the workspace: an x/y rectangle in the world [m]."""

    x_min_m: float
    x_max_m: float
    y_min_m: float
    y_max_m: float

    def __post_init__(self) -> None:
        if self.x_max_m < self.x_min_m or self.y_max_m < self.y_min_m:
            raise ConfigError("region bounds must be ordered (min <= max)")

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(N,) bool: which (N,3) points [m] lie inside the rectangle."""
        return np.asarray(
            (points[:, 0] >= self.x_min_m)
            & (points[:, 0] <= self.x_max_m)
            & (points[:, 1] >= self.y_min_m)
            & (points[:, 1] <= self.y_max_m)
        )


@dataclass(frozen=True)
class PerceptionRequest:
    """One perception query.

    Fields:
        frames: the RGB-D views (each carries its camera), fused into one cloud.
        query: the text query (an object name for ``sim``, a rule for ``geometric``, a phrase for ``vlm``).
        labels: object name -> simulator body id (used by ``sim``).
        table_height_m: height of the table top [m], if known (used by ``geometric``).
        regions: named workspace regions (used by ``geometric``'s ``region:NAME`` rule).
        denoise: apply a masked depth median before back-projection (for noisy depth).
        occluded: per frame, an (H,W) bool mask of pixels that show something in front of the
            objects (a demonstrator's hands); every backend leaves them out of the object. Empty:
            none.
        anchors: (K,3) world points the queried object is known to touch [m] (a demonstrator's
            contact points; used by ``geometric``'s ``near`` rule).
    """

    frames: Sequence[RGBDFrame]
    query: str
    labels: Mapping[str, int] = field(default_factory=dict)
    table_height_m: float | None = None
    regions: Mapping[str, RegionBox] = field(default_factory=dict)
    denoise: bool = False
    occluded: Sequence[np.ndarray] = ()
    anchors: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not self.frames:
            raise PerceptionError(f"query '{self.query}': no RGB-D frames given")
        if self.occluded and len(self.occluded) != len(self.frames):
            raise PerceptionError(
                f"query '{self.query}': {len(self.occluded)} occlusion masks for {len(self.frames)} frames"
            )

    def unoccluded(self, masks: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Each frame's entry of ``masks`` without its :attr:`occluded` pixels."""
        if not self.occluded:
            return [np.asarray(m, dtype=bool) for m in masks]
        return [
            np.asarray(m, dtype=bool) & ~np.asarray(o, dtype=bool)
            for m, o in zip(masks, self.occluded, strict=True)
        ]


@dataclass(frozen=True)
class PerceptionResult:
    """The object found for a query: a mask per frame (H,W) bool and the fused world cloud (N,3) [m]."""

    query: str
    backend: str
    masks: tuple[np.ndarray, ...]
    cloud: np.ndarray


class PerceptionBackend(ABC):
    """Base class of a perception backend plugin (hook ``binomap_perception_backends``)."""

    name: str = ""

    @abstractmethod
    def perceive(self, request: PerceptionRequest) -> PerceptionResult:
        """Find the object of ``request.query``.

        Raises:
            PerceptionError: nothing matches the query, or its mask or cloud is empty or degenerate.
        """


def cloud_from_masks(
    frames: Sequence[RGBDFrame], masks: Sequence[np.ndarray], query: str, backend: str, denoise: bool = False
) -> PerceptionResult:
    """Back-project every frame's mask and fuse the points into one world cloud [m].

    Raises:
        PerceptionError: all masks are empty, or the fused cloud has fewer than
            :data:`~binomap_core.geometry.cloud.MIN_POINTS` points or is degenerate.
    """
    masks = tuple(np.asarray(m, dtype=bool) for m in masks)
    if not any(m.any() for m in masks):
        raise PerceptionError(f"query '{query}' ({backend}): the object mask is empty in every view")
    parts = []
    for frame, mask in zip(frames, masks, strict=True):
        depth = masked_median(frame.depth_m, mask, MEDIAN_WINDOW) if denoise else frame.depth_m
        parts.append(back_project(depth, frame.camera, mask).points)
    cloud = np.vstack(parts)
    if len(cloud) < MIN_POINTS:
        raise PerceptionError(
            f"query '{query}' ({backend}): the object cloud has {len(cloud)} points with valid depth, "
            f"at least {MIN_POINTS} are needed"
        )
    if float(np.ptp(cloud, axis=0).max()) < 1e-4:
        raise PerceptionError(f"query '{query}' ({backend}): the object cloud is degenerate (a single point)")
    return PerceptionResult(query, backend, masks, cloud)

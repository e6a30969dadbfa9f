"""The demonstrated object as learning knows it: segmented from the demo's frame at t_s, its size
and placement estimated from that view, and o_base taken from either.

What a demonstration holds is all that is read: the frames, the camera, the hands, the skill and
the object's category (with its initial state from the task pair) and the annotated window.

- **Segmentation**: the frame at t_s (annotated, else the one stage 1 detects) is segmented by a
  perception backend (``geometric`` by default), the hands' pixels left out
  (:mod:`binomap_core.perception.demo_view`). Without an annotated window, stage 1 first detects it
  against the object segmented in frame 0, before the hands arrive.
- **Estimate**: the category's size parameters and the placement are fitted to that view
  (:func:`~binomap_core.perception.instance_fit.fit_instance`), optionally together with frame 0's:
  the object stands where it stands at t_s until the hands reach it, and there they cover none of
  it.
- **o_base**: ``segmented`` is the view's own cloud: one side of the object only, so the far
  surfaces that Eq. 4 measures to are missing. ``completed`` is the fitted instance at the
  estimated placement as the robot's two default cameras see it: the digital twin's cloud.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from binomap_core.demo.loader import Demo
from binomap_core.demo.models import ObjectPlacement
from binomap_core.geometry.cloud import voxel_downsample
from binomap_core.objects import get_category
from binomap_core.perception.demo_view import DemoView, HandMaskSettings, demo_view, segment_view
from binomap_core.perception.instance_fit import FitSettings, InstanceEstimate, ObjectView, fit_instance
from binomap_core.perception.measure import TableWorld
from binomap_core.stages.extract import ExtractSettings, extract
from binomap_core.stages.trajectories import CoarseTrajectory

BaseCloud = Literal["completed", "segmented"]
BASE_CLOUDS: tuple[BaseCloud, ...] = ("completed", "segmented")

BASE_CLOUD_VOXEL_M = 0.003
"""Voxel size o_base is thinned to [m]."""
FIRST_FRAME = 0
"""The frame segmented to detect an unannotated contact window in, and fitted beside t_s: the
object stands still and the hands have not reached it yet [-]."""


@dataclass(frozen=True)
class SegmentedObject:
    """The object segmented in one frame: the demo ``view`` of it, its ``mask`` (H,W) in the view's
    pixels and its ``cloud`` (N,3) in the task frame [m]."""

    view: DemoView
    mask: np.ndarray
    cloud: np.ndarray

    def object_view(self, min_height_m: float = FitSettings.min_height_m) -> ObjectView:
        """The view as the instance fit reads it."""
        frame = self.view.frame
        return ObjectView.from_frame(frame.camera, frame.depth_m, self.mask, self.view.occluded, min_height_m)


def segment_demo_object(
    demo: Demo, frame: int, backend: str = "geometric", hands: HandMaskSettings | None = None
) -> SegmentedObject:
    """The manipulated object in frame ``frame`` of ``demo``, found by perception ``backend``.

    Raises:
        InputError: ``frame`` is not a frame of the demo, or ``backend`` is ``sim``.
        PerceptionError: no object is found.
        UnknownPluginError: no such backend.
    """
    view = demo_view(demo, frame, hands)
    result = segment_view(view, backend, demo.meta.object_query)
    return SegmentedObject(view, result.masks[0], voxel_downsample(result.cloud, BASE_CLOUD_VOXEL_M))


def extract_demo(
    demo: Demo, settings: ExtractSettings | None = None, backend: str = "geometric"
) -> tuple[CoarseTrajectory, SegmentedObject]:
    """Stage 1 with o_base segmented at t_s: the coarse trajectory (its ``object_cloud`` that
    segmentation) and the segmented object.

    Raises:
        InputError, PerceptionError: as :func:`~binomap_core.stages.extract.extract` and
            :func:`segment_demo_object`.
    """
    meta = demo.meta
    if meta.t_s is not None and meta.t_e is not None:
        seen = segment_demo_object(demo, meta.t_s, backend)
        return extract(demo, settings, seen.cloud), seen
    coarse = extract(demo, settings, segment_demo_object(demo, FIRST_FRAME, backend).cloud)
    seen = segment_demo_object(demo, round(coarse.t_s * meta.fps), backend)
    return coarse.model_copy(update={"object_cloud": seen.cloud}), seen


def object_views(
    demo: Demo, seen: SegmentedObject, backend: str = "geometric", first_frame: bool = False
) -> list[SegmentedObject]:
    """The views the estimate fits: ``seen`` (at t_s) and, with ``first_frame`` and t_s later than
    it, the object segmented in :data:`FIRST_FRAME`.

    Raises:
        PerceptionError: no object is found in the first frame.
    """
    if not first_frame or seen.view.index == FIRST_FRAME:
        return [seen]
    return [seen, segment_demo_object(demo, FIRST_FRAME, backend)]


def estimate_instance(
    views: list[SegmentedObject], category: str, state: str, settings: FitSettings | None = None
) -> InstanceEstimate:
    """The size parameters and placement of the ``category`` instance in ``state`` that the
    segmented views show (the yaw resolved towards the task's canonical 0 where they cannot tell).

    Raises:
        PerceptionError: a view holds too little of the object.
        UnknownPluginError: no such category.
    """
    s = settings or FitSettings()
    return fit_instance(get_category(category), state, [v.object_view(s.min_height_m) for v in views], s)


def twin_cloud(
    category: str, size: Mapping[str, float], placement: ObjectPlacement, state: str
) -> np.ndarray:
    """The instance of ``size`` in ``state`` at ``placement`` (task frame, table top at z = 0) as the
    robot's two default cameras see it once it has settled, segmented by the simulator, task frame
    [m]: o_base completed from the estimate."""
    cat = get_category(category)
    with TableWorld() as world:
        centre = np.asarray(world.table.centre_xy_m, dtype=np.float64)
        at = (float(centre[0] + placement.x), float(centre[1] + placement.y))
        spawned = world.spawn(cat, size, at, yaw_rad=placement.yaw, state=state)
        world.settle(spawned)
        cloud = world.object_cloud(spawned.body_id, world.cameras_for(cat, size, at))
        origin = np.array([centre[0], centre[1], world.table.top_height_m])
    return voxel_downsample(cloud - origin, BASE_CLOUD_VOXEL_M)

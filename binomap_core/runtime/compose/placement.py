"""A task's scene with its objects placed anew by seed (``binomap run --seed K``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from binomap_core.errors import BinomapError, InputError
from binomap_core.runtime.compose.task import Task
from binomap_core.scenes.world import sample_placements


def placed_anew(task: Task, seed: int) -> Task:
    """``task`` with every object of its scene placed anew, by ``seed``, inside the scene's placement
    region with ``clearance_m`` between the footprints (:func:`sample_placements`); sizes, states
    and everything else stay as written.

    Raises:
        InputError: the region holds no collision-free placement of every object (naming the
            scene file).
    """
    scene = task.scene
    try:
        placed = sample_placements(scene.objects, scene.placement_region, seed)
    except BinomapError as exc:
        raise InputError(str(exc), path=task.scene_path, field="placement_region") from None
    placements = {p.name: p for p in placed}
    objects = [
        o.model_copy(
            update={
                "position_xy_m": np.array([placements[o.name].x, placements[o.name].y]),
                "yaw_rad": placements[o.name].yaw,
            }
        )
        for o in scene.objects
    ]
    return replace(task, scene=scene.model_copy(update={"objects": objects}))

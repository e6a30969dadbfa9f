"""Perceiving one object of a scene file: build it headless, let it settle, render its cameras and
segment the object, giving its cloud in the scene's task frame (stage 3's input)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binomap_core.errors import InputError
from binomap_core.scenes.model import SceneFile


@dataclass(frozen=True)
class SceneCloud:
    """An object perceived in a scene: its ``name``, ``category``, the ``cloud`` (N,3) in the scene's
    task frame [m] and ``T_world_task``, the 4x4 pose of that frame in the scene's world [m]."""

    name: str
    category: str
    cloud: np.ndarray
    T_world_task: np.ndarray


def scene_task_frame(scene: SceneFile) -> np.ndarray:
    """The task frame of a scene (4x4, world) [m]: the placement region's centre on the table top,
    world axes (the frame of the task pairs' poses)."""
    T = np.eye(4)
    T[:2, 3] = scene.placement_region.centre_xy
    T[2, 3] = scene.table.top_height_m
    return T


def perceive_scene_object(
    scene: SceneFile,
    object_name: str | None = None,
    backend: str = "sim",
    seed: int = 0,
    settle_s: float = 2.0,
) -> SceneCloud:
    """Build ``scene`` headless (table and objects), let it settle, render its cameras and segment
    ``object_name`` (default: the first object) with perception ``backend``: ``sim`` queries the
    object by name, ``geometric`` takes the largest cluster on the table.

    Raises:
        InputError: the scene has no such object (the message lists them).
        PerceptionError: the object is not seen.
        UnknownPluginError: an unknown backend.
    """
    import pybullet as p

    from binomap_core.perception import PerceptionRequest, get_backend
    from binomap_core.scenes.predicates import settle
    from binomap_core.scenes.world import build_scene
    from binomap_core.sensing import render_all

    if not scene.objects:
        raise InputError("the scene has no objects", field="objects")
    names = [o.name for o in scene.objects]
    name = object_name or names[0]
    if name not in names:
        raise InputError(f"the scene has no object '{name}' (objects: {', '.join(names)})", field="objects")
    perceiver = get_backend(backend)
    client = p.connect(p.DIRECT)
    try:
        bodies = build_scene(client, scene)
        ids = [i for o in bodies.objects.values() for i in (o.body_id, *o.companion_ids)]
        settle(client, ids, scene.physics.timestep_s, 0.25, settle_s)
        frames = render_all(client, scene.resolved_cameras(), None, seed)
    finally:
        p.disconnect(client)
    request = PerceptionRequest(
        frames,
        name if backend == "sim" else "largest",
        labels={n: o.body_id for n, o in bodies.objects.items()},
        table_height_m=scene.table.top_height_m,
    )
    world = perceiver.perceive(request).cloud
    T = scene_task_frame(scene)
    category = scene.objects[names.index(name)].category
    return SceneCloud(name, category, np.asarray(world - T[:3, 3]), T)

"""Perceiving one object of a scene: segmenting it in rendered views with a perception backend,
and the scene's robot-less view (its table and objects settled, rendered from its cameras) that
gives its cloud in the scene's task frame (stage 3's input)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from binomap_core.errors import InputError
from binomap_core.scenes.model import SceneFile
from binomap_core.sensing import RGBDFrame


@dataclass(frozen=True)
class SceneCloud:
    """An object perceived in a world: its ``name``, ``category``, the ``cloud`` (N,3) in the task
    frame [m] and ``T_world_task``, the 4x4 pose of that frame in the world that was rendered [m]."""

    name: str
    category: str
    cloud: np.ndarray
    T_world_task: np.ndarray


def segment_object(
    frames: Sequence[RGBDFrame], labels: Mapping[str, int], name: str, backend: str, table_height_m: float
) -> np.ndarray:
    """The world cloud (N,3) [m] of object ``name`` in ``frames`` found by perception ``backend``:
    ``sim`` queries the object by name (``labels``: object name -> body id), ``geometric`` takes the
    largest cluster on the table at ``table_height_m`` [m].

    Raises:
        PerceptionError: the object is not seen.
        UnknownPluginError: an unknown backend.
    """
    from binomap_core.perception import PerceptionRequest, get_backend

    request = PerceptionRequest(
        frames, name if backend == "sim" else "largest", labels=labels, table_height_m=table_height_m
    )
    return np.asarray(get_backend(backend).perceive(request).cloud)


def perceive_scene_object(
    scene: SceneFile,
    object_name: str | None = None,
    backend: str = "sim",
    seed: int = 0,
    settle_s: float = 2.0,
) -> SceneCloud:
    """Build the robot-less view of ``scene`` headless (its table and objects), let it settle,
    render its cameras and segment ``object_name`` (default: the first object) with perception
    ``backend`` (see :func:`segment_object`).

    Raises:
        InputError: the scene has no such object (the message lists them).
        PerceptionError: the object is not seen.
        UnknownPluginError: an unknown backend.
    """
    import pybullet as p

    from binomap_core.perception import get_backend
    from binomap_core.scenes.predicates import settle
    from binomap_core.scenes.world import build_scene
    from binomap_core.sensing import render_all

    if not scene.objects:
        raise InputError("the scene has no objects", field="objects")
    names = [o.name for o in scene.objects]
    name = object_name or names[0]
    if name not in names:
        raise InputError(f"the scene has no object '{name}' (objects: {', '.join(names)})", field="objects")
    get_backend(backend)
    client = p.connect(p.DIRECT)
    try:
        bodies = build_scene(client, scene)
        ids = [i for o in bodies.objects.values() for i in (o.body_id, *o.companion_ids)]
        settle(client, ids, scene.physics.timestep_s, 0.25, settle_s)
        frames = render_all(client, scene.resolved_cameras(), None, seed)
    finally:
        p.disconnect(client)
    labels = {n: o.body_id for n, o in bodies.objects.items()}
    world = segment_object(frames, labels, name, backend, scene.table.top_height_m)
    T = scene.task_frame()
    category = scene.objects[names.index(name)].category
    return SceneCloud(name, category, np.asarray(world - T[:3, 3]), T)

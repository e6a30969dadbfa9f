"""The scene as a planner sees it: the World built for a scene file, let settle, and each object
as perception finds it (:func:`observe`).

With the ``sim`` backend the objects are the scene's own, each judged from its settled physics
pose: its state by the composer's orientation classes (the ``upright`` predicate's 20 deg
tolerance), its position and exact extent from its pose and pieces, its size as the scene's instance
name and its colour from the colour its body is drawn in. This is what the planner benchmark uses,
so that it measures the planner alone.

With another backend (``vlm``: an open-vocabulary detector) the objects are what the backend finds
for a text query per registered object category (``bowl``, ``heavy basket``): each found object
is named ``<category>_<k>`` (``bowl_1``, ``bowl_2``, ...), placed and sized from its cloud and
coloured from its pixels. A query is asked again with the objects already found left out of the
views, until the backend finds nothing more (a detector that keeps finding the same box then finds
an empty mask). A task names scene objects (the composer resolves names against its scene), so
each found object is matched to the scene object of its category whose settled footprint holds the
found cloud's centre: that is its :attr:`~binomap_core.runtime.instruct.base.ObservedObject.scene_name`,
which the task names, and its state is that body's judged state (a cloud alone does not tell an
inverted bowl from an upright one here). A found object no scene object holds has no scene name
and the state ``unknown``; a backend that takes no text queries (``geometric``, whose queries are
rules) finds nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from binomap_core import plugins
from binomap_core.errors import ConfigError, PerceptionError
from binomap_core.models import Pose
from binomap_core.objects import STATE_ROTATIONS, ObjectCategory, get_category
from binomap_core.perception import PerceptionRequest, get_backend
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.execution.runner import RolloutRunner
from binomap_core.runtime.instruct.base import ObservedObject, SceneObservation
from binomap_core.runtime.instruct.colours import colour_word
from binomap_core.runtime.world import World, WorldLayout
from binomap_core.scenes.model import SceneFile, load_scene
from binomap_core.scenes.predicates import orientation_class
from binomap_core.sensing import RGBDFrame
from binomap_core.tasks.predicates import ORIENTATION_TOLERANCE_DEG

SETTLE_REST_S = 0.25
"""How long every object must stay still before it is judged [s] (as the scene's robot-less view)."""
SETTLE_MAX_S = 2.0
"""The longest the World is let settle [s]."""
LYING_STATES: tuple[str, ...] = ("toppled", "lying", "face_down")
"""The states of an object whose up axis lies on the table."""
MAX_PER_CATEGORY = 8
"""The most objects a text query per category is asked for, with those found left out [-]."""
UNKNOWN_STATE = "unknown"
"""The state of a found object no scene object holds."""


def observe(
    scene_path: str | Path,
    robot: str | None = None,
    backend: str = "sim",
    *,
    image: bool = True,
    seed: int = 0,
    runner: RolloutRunner | None = None,
    catalog: Catalog | None = None,
) -> SceneObservation:
    """Build the World of the scene at ``scene_path`` on ``robot`` (default: the scene's), as
    ``binomap run`` does, let it settle, and perceive its objects with ``backend`` (module
    docstring).

    Args:
        scene_path: the scene file.
        robot: a registered robot overriding the scene's.
        backend: the perception backend that finds the objects.
        image: render the scene's first camera (the default pair's front-left one when the scene
            names none) for :attr:`SceneObservation.image`.
        seed: the World's seed and the renderer's.
        runner: a rollout runner of the robot to build the World on (default: a new one, closed
            afterwards).
        catalog: the registries (default: the process-wide ones).

    Raises:
        InputError: the scene file is missing or malformed, or its robot, an object's category
            or size is unknown.
        ConfigError: an unknown robot or perception backend (naming the closest), or a runner of
            another robot.
    """
    scene = load_scene(scene_path)
    catalog = catalog or Catalog.build()
    name = robot or scene.robot
    if name not in catalog.robots:
        raise ConfigError(
            f"unknown robot '{name}'", field="--robot", choices=catalog.robots.names(), value=name
        )
    if backend not in catalog.perception:
        raise ConfigError(
            f"unknown perception backend '{backend}'",
            field="--backend",
            choices=catalog.perception.names(),
            value=backend,
        )
    if runner is not None and runner.adapter.name != name:
        raise ConfigError(
            f"the runner is one of robot '{runner.adapter.name}', not of '{name}'", field="runner"
        )
    own = runner is None
    runner = runner or RolloutRunner(plugins.get("robot", name))
    try:
        world = runner.world(WorldLayout.from_scene(scene), seed)
        world.settle(SETTLE_REST_S, SETTLE_MAX_S)
        if backend == "sim":
            frames = world.frames(seed, limit=1) if image else []
            objects = tuple(_scene_object(world, scene, catalog, obj.name) for obj in scene.objects)
        else:
            frames = world.frames(seed)
            objects = _found_objects(world, scene, catalog, backend, frames)
    finally:
        if own:
            runner.close()
    return SceneObservation(
        Path(scene_path), name, backend, objects, frames[0].rgb if image and frames else None
    )


def judged_state(T_task_link: np.ndarray, category: str, declared: str, catalog: Catalog) -> str:
    """The state of an object of ``category`` whose link pose (4x4, task frame) is ``T_task_link``.

    ``upright`` and ``inverted`` are the composer's orientation classes (within the ``upright``
    predicate's tolerance of up or down); ``tilted`` lies between them. An object on its side is
    given the name its category's task pairs use for that (a cup is ``toppled``, a bottle
    ``lying``, a box ``face_down``), the one whose body axis points down as it does when the
    category has several, else ``declared`` (the scene's) when it is such a name, else ``lying``.
    """
    orientation = orientation_class(T_task_link, ORIENTATION_TOLERANCE_DEG)
    if orientation != "lying":
        return orientation
    names = sorted(
        {e.obj.initial_state for e in catalog.task_pairs if e.obj.category == category} & set(LYING_STATES)
    )
    if not names:
        return declared if declared in LYING_STATES else "lying"
    down = T_task_link[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    return max(names, key=lambda s: float(STATE_ROTATIONS[s].inv().apply([0.0, 0.0, -1.0]) @ down))


def _task_pose(world: World, name: str) -> np.ndarray:
    """Object ``name``'s link pose in the task frame (4x4) [m]."""
    return np.linalg.inv(world.adapter.task_to_world()) @ world.pose(name)


def declared_observation(scene_path: Path) -> SceneObservation:
    """The scene file's objects as the ``sim`` backend would observe them before anything moves, with
    no physics: each object's name, category, declared state and position as the file writes them,
    its extent from its category's geometry in that state, its instance name and its colour (for
    planning without building a World, as the planner benchmarks' and tests' fixtures do)."""
    scene = load_scene(scene_path)
    objects = []
    for obj in scene.objects:
        category = get_category(obj.category)
        size = category.resolve_size(obj.size)
        pose = category.spawn_pose_matrix(size.size, Pose.from_matrix(np.eye(4)), obj.state)
        lo, hi = category.world_bounds(size.size, pose)
        objects.append(
            ObservedObject(
                obj.name,
                obj.category,
                obj.state,
                (float(obj.position_xy_m[0]), float(obj.position_xy_m[1])),
                (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - lo[2])),
                size=None if size.name == "custom" else size.name,
                colour=colour_word(category.rgba) if _own_colour(category) else None,
                scene_name=obj.name,
            )
        )
    return SceneObservation(Path(scene_path), scene.robot, "sim", tuple(objects))


def _own_colour(category: ObjectCategory) -> bool:
    """Whether the category gives its objects a colour of their own (not the base class's grey)."""
    return type(category).rgba != ObjectCategory.rgba


def _scene_object(world: World, scene: SceneFile, catalog: Catalog, name: str) -> ObservedObject:
    """A scene object as the ``sim`` backend gives it: judged from its settled pose."""
    obj = next(o for o in scene.objects if o.name == name)
    category = get_category(obj.category)
    T = _task_pose(world, name)
    lo, hi = category.world_bounds(dict(world.layout.object(name).size), T)
    size = category.resolve_size(obj.size).name
    colour = None
    if _own_colour(category):
        shapes = world.backend.client.getVisualShapeData(world.spawned(name).body_id)
        colour = colour_word(shapes[0][7]) if shapes else None
    centre = scene.placement_region.centre_xy
    return ObservedObject(
        name,
        obj.category,
        judged_state(T, obj.category, obj.state, catalog),
        (float(T[0, 3] + centre[0]), float(T[1, 3] + centre[1])),
        (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2] - lo[2])),
        size=None if size == "custom" else size,
        colour=colour,
        scene_name=name,
    )


def _found_objects(
    world: World, scene: SceneFile, catalog: Catalog, backend: str, frames: Sequence[RGBDFrame]
) -> tuple[ObservedObject, ...]:
    """What ``backend`` finds for a text query per registered category (module docstring)."""
    perceiver = get_backend(backend)
    T = world.adapter.task_to_world()
    table_top = world.adapter.embodiment.table.top_height_m
    found: list[ObservedObject] = []
    for entry in catalog.categories:
        seen = [np.zeros(f.depth_m.shape, dtype=bool) for f in frames]
        for k in range(1, MAX_PER_CATEGORY + 1):
            request = PerceptionRequest(
                frames,
                entry.name.replace("_", " "),
                labels=world.labels,
                table_height_m=table_top,
                occluded=tuple(seen) if k > 1 else (),
            )
            try:
                result = perceiver.perceive(request)
            except PerceptionError:
                break
            cloud = (np.asarray(result.cloud) - T[:3, 3]) @ T[:3, :3]
            found.append(_found_object(world, scene, catalog, entry.name, k, cloud, frames, result.masks))
            seen = [s | m for s, m in zip(seen, result.masks, strict=True)]
    return tuple(found)


def _found_object(
    world: World,
    scene: SceneFile,
    catalog: Catalog,
    category: str,
    k: int,
    cloud: np.ndarray,
    frames: Sequence[RGBDFrame],
    masks: Sequence[np.ndarray],
) -> ObservedObject:
    """One found object (task-frame ``cloud`` [m]), matched to the scene object of its category
    whose settled footprint holds the cloud's centre."""
    lo, hi = cloud.min(axis=0), cloud.max(axis=0)
    centre_xy = 0.5 * (lo[:2] + hi[:2])
    match, state = None, UNKNOWN_STATE
    for obj in scene.objects:
        if obj.category != category:
            continue
        T = _task_pose(world, obj.name)
        size = dict(world.layout.object(obj.name).size)
        radius = get_category(category).footprint_radius(size, obj.state)
        if float(np.linalg.norm(T[:2, 3] - centre_xy)) <= radius:
            match, state = obj.name, judged_state(T, category, obj.state, catalog)
            break
    pixels = [f.rgb[m] for f, m in zip(frames, masks, strict=True) if m.any()]
    colour = colour_word(np.concatenate(pixels).mean(axis=0) / 255.0) if pixels else None
    region = scene.placement_region.centre_xy
    return ObservedObject(
        f"{category}_{k}",
        category,
        state,
        (float(centre_xy[0] + region[0]), float(centre_xy[1] + region[1])),
        (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(hi[2])),
        colour=colour,
        scene_name=match,
    )

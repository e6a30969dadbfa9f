"""Loading a task file: its scene, its robot and every step, checked before anything moves."""

from __future__ import annotations

from pathlib import Path

import pluggy

from binomap_core.errors import BinomapError, ConfigError
from binomap_core.io import parse_model, read_yaml
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.holding import check_holding
from binomap_core.runtime.compose.keys import TaskFile
from binomap_core.runtime.compose.resolve import Scope, TaskState, is_file, resolve_steps
from binomap_core.runtime.compose.source import SourceFile, read_task_file
from binomap_core.runtime.compose.task import Task
from binomap_core.scenes.model import SceneFile, load_scene


def load_task(
    path: str | Path,
    *,
    robot: str | None = None,
    require_primitives: bool = True,
    plugins: pluggy.PluginManager | None = None,
) -> Task:
    """Load and check the task file at ``path``: its keys, its scene (and the scene's object
    categories and sizes), the robot, and every step with its includes expanded.

    Args:
        path: the task file (YAML).
        robot: a robot that overrides the task's and the scene's (``--robot``).
        require_primitives: a primitive file that does not exist is an error. With ``False`` it is
            listed in :attr:`Task.missing_primitives` instead (``binomap validate`` does this, so
            that a task validates before its primitives are learned); a primitive file that exists
            is checked either way.
        plugins: the plugin manager whose registries the task is checked against (default: the
            process-wide one).

    Raises:
        InputError: the first problem found, as one error naming ``file:line:column``, the key,
            what was expected and, for an unknown name, the closest registered one; or a grasping
            step out of order (:func:`~binomap_core.runtime.compose.holding.check_holding`).
        PluginError: a registered step type is malformed.
    """
    catalog = Catalog.build(plugins)
    source, task_file = read_task_file(Path(path))
    scene_path = source.path.parent / task_file.scene
    if not is_file(scene_path):
        raise source.error(("scene",), f"no such scene file: {scene_path}")
    scene, scene_source = _read_scene(scene_path)
    _check_scene(catalog, scene, scene_source)
    state = TaskState(
        catalog,
        scene,
        scene_path,
        _robot(catalog, robot, source, task_file, scene_source, scene),
        require_primitives,
        includes=(source.path.resolve(),),
    )
    steps = resolve_steps(state, source, task_file.steps, ("steps",), Scope(), "", 0)
    task = Task(task_file.name, source.path, scene_path, scene, state.robot, steps, tuple(state.missing))
    check_holding(task)
    return task


def validate_task(path: Path) -> Task:
    """:func:`load_task` as ``binomap validate`` runs it: primitives not learned yet are listed in
    the task, not errors."""
    return load_task(path, require_primitives=False)


def _read_scene(path: Path) -> tuple[SceneFile, SourceFile]:
    """The scene file at ``path`` and, for locating errors in it, its source."""
    if path.suffix.lower() not in {".yaml", ".yml"}:
        return load_scene(path), SourceFile(path, None)
    data, node = read_yaml(path)
    return parse_model(SceneFile, data, path, node), SourceFile(path, node)


def _check_scene(catalog: Catalog, scene: SceneFile, source: SourceFile) -> None:
    """Every scene object's category must be registered and its size valid."""
    for i, obj in enumerate(scene.objects):
        if obj.category not in catalog.categories:
            raise source.error(
                ("objects", i, "category"),
                f"unknown object category '{obj.category}'",
                choices=catalog.categories.names(),
                value=obj.category,
            )
        try:
            catalog.categories.get(obj.category).resolve_size(obj.size)
        except BinomapError as exc:
            raise source.error(("objects", i, "size"), str(exc)) from None


def _robot(
    catalog: Catalog,
    override: str | None,
    source: SourceFile,
    task_file: TaskFile,
    scene_source: SourceFile,
    scene: SceneFile,
) -> str:
    """The robot: ``override``, else the task's, else the scene's; it must be registered."""
    names = catalog.robots.names()
    if override is not None:
        if override not in catalog.robots:
            raise ConfigError(f"unknown robot '{override}'", field="--robot", choices=names, value=override)
        return override
    where, name = (source, task_file.robot) if task_file.robot is not None else (scene_source, scene.robot)
    if name not in catalog.robots:
        raise where.error(("robot",), f"unknown robot '{name}'", choices=names, value=name)
    return name

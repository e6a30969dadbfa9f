"""The binomap file types: a name per kind, its model, and one validator for any path."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binomap_core.errors import InputError, UnknownPluginError
from binomap_core.io import load_model, read_json, read_yaml
from binomap_core.models.base import VersionedFile

FILE_KINDS: dict[str, str] = {
    "primitive": "binomap_core.models:BimanualPrimitive",
    "joint_trajectory": "binomap_core.models:JointTrajectory",
    "scene": "binomap_core.scenes.model:SceneFile",
    "coarse_trajectory": "binomap_core.stages.trajectories:CoarseTrajectory",
    "refined_trajectory": "binomap_core.stages.trajectories:RefinedTrajectory",
    "demo": "binomap_core.demo.models:DemoMeta",
    "hand_keypoints": "binomap_core.demo.models:HandKeypoints",
    "workspace": "binomap_core.runtime.workspace.model:Workspace",
    "task": "binomap_core.runtime.compose.keys:TaskFile",
}
"""File kind -> ``module:Model`` of its pydantic model (a :class:`VersionedFile`)."""

FILE_LOADERS: dict[str, str] = {"task": "binomap_core.runtime.compose.load:validate_task"}
"""Kinds whose files need more than their model to be valid (a task's scene, names and includes)
-> ``module:function(path)`` that loads and checks one."""

SCHEMA_BUILDERS: dict[str, str] = {"task": "binomap_core.runtime.compose.schema:task_json_schema"}
"""Kinds whose JSON Schema depends on the plugins (a task's step types) -> ``module:function()``."""

PATH_LOADERS: dict[str, str] = {"demo": "binomap_core.demo.loader:DEMO_LOADER"}
"""Kinds that are not one JSON/YAML document (a demo folder, a CSV) -> ``module:function(path)``."""


@dataclass(frozen=True)
class Validated:
    """The result of :func:`validate_path`: the detected kind and the loaded object."""

    path: str
    kind: str
    obj: Any


def _resolve(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)


def model_for(kind: str) -> type[VersionedFile]:
    """The model class of file kind ``kind``.

    Raises:
        UnknownPluginError: no such file kind (the message lists them).
    """
    if kind not in FILE_KINDS:
        raise UnknownPluginError("file kind", kind, FILE_KINDS)
    model: type[VersionedFile] = _resolve(FILE_KINDS[kind])
    return model


def json_schema(kind: str) -> dict[str, Any]:
    """The JSON Schema of file kind ``kind``."""
    model = model_for(kind)
    schema: dict[str, Any] = (
        _resolve(SCHEMA_BUILDERS[kind])() if kind in SCHEMA_BUILDERS else model.model_json_schema()
    )
    return schema


def _path_kind(path: Path) -> str | None:
    for kind, ref in PATH_LOADERS.items():
        detector: Callable[[Path], bool] = getattr(_resolve(ref), "detects", lambda p: False)
        if detector(path):
            return kind
    return None


def validate_path(path: str | Path) -> Validated:
    """Load and fully validate any binomap file or folder, detecting its kind.

    Raises:
        InputError: the path is missing, unreadable, of no known kind, or invalid (the message
            names the file, the field and, for YAML, the line).
    """
    p = Path(path)
    if not p.exists():
        raise InputError("no such file or folder", path=p)
    special = _path_kind(p)
    if special is not None:
        return Validated(str(p), special, _resolve(PATH_LOADERS[special])(p))
    if p.is_dir():
        raise InputError("is a folder but not a demo folder (no demo.json inside)", path=p)
    data = read_yaml(p)[0] if p.suffix.lower() in {".yaml", ".yml"} else read_json(p)
    kind = data.get("kind") if isinstance(data, dict) else None
    if not isinstance(kind, str) or kind not in FILE_KINDS:
        raise InputError(
            f"unknown or missing file kind {kind!r} (known: {', '.join(sorted(FILE_KINDS))})",
            path=p,
            field="kind",
        )
    if kind in FILE_LOADERS:
        return Validated(str(p), kind, _resolve(FILE_LOADERS[kind])(p))
    return Validated(str(p), kind, load_model(model_for(kind), p))

"""The JSON Schema of task files (``binomap schema task``), with every registered step type."""

from __future__ import annotations

from typing import Any

import pluggy
from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import STEP_DEF, TaskFile


def task_json_schema(plugins: pluggy.PluginManager | None = None) -> dict[str, Any]:
    """The task file's JSON Schema: the file's keys, and a step as any one of the registered step
    types' models (``$defs/TaskStep``), each of which requires its own type key and forbids others.
    ``plugins`` gives the step types (default: the process-wide manager)."""
    steps = [entry.obj.model for entry in Catalog.build(plugins).steps]
    models: list[type[BaseModel]] = [TaskFile, *dict.fromkeys(steps)]
    refs, top = models_json_schema([(m, "validation") for m in models])
    defs: dict[str, Any] = top["$defs"]
    schema: dict[str, Any] = defs.pop(refs[(TaskFile, "validation")]["$ref"].rsplit("/", 1)[-1])
    defs[STEP_DEF] = {
        "title": "Step",
        "description": "A step: exactly one key names its type and holds its main argument.",
        "anyOf": [refs[(m, "validation")] for m in models[1:]],
    }
    return {**schema, "$defs": defs}

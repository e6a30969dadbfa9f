"""The registries a task is checked against: step types, predicates, skills, task pairs, robots,
object categories, perception backends and grasp generators, all from one plugin manager."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pluggy

from binomap_core import plugins
from binomap_core.errors import PluginError
from binomap_core.plugins import Registry
from binomap_core.runtime.compose.keys import COMMON_KEYS, StepKeys
from binomap_core.tasks.model import TaskPair


@dataclass(frozen=True)
class Catalog:
    """The registered names a task may use, by kind."""

    steps: Registry[Any]
    predicates: Registry[Any]
    skills: Registry[Any]
    task_pairs: Registry[Any]
    robots: Registry[Any]
    categories: Registry[Any]
    perception: Registry[Any]
    grasp_generators: Registry[Any]

    @classmethod
    def build(cls, pm: pluggy.PluginManager | None = None) -> Catalog:
        """The registries of ``pm`` (default: the process-wide manager's cached ones).

        Raises:
            PluginError: a step type's model is not a :class:`StepKeys` with a key of the type's
                name, or the type's name is one of the common keys.
        """

        def get(kind: str) -> Registry[Any]:
            return plugins.registry(kind) if pm is None else plugins.collect(kind, pm)

        catalog = cls(
            get("composer_step"),
            get("composer_predicate"),
            get("skill"),
            get("task_pair"),
            get("robot"),
            get("object_category"),
            get("perception_backend"),
            get("grasp_generator"),
        )
        for entry in catalog.steps:
            _check_step_type(entry)
        return catalog

    def task_pair(self, skill: str, category: str) -> TaskPair | None:
        """The task pair of ``skill`` on objects of ``category``, if one is registered."""
        for entry in self.task_pairs:
            if entry.obj.skill == skill and entry.obj.category == category:
                pair: TaskPair = entry.obj
                return pair
        return None


def _check_step_type(entry: plugins.Registration[Any]) -> None:
    step = entry.obj
    model = getattr(step, "model", None)
    where = f"step type '{entry.name}' (plugin {entry.plugin})"
    if not (isinstance(model, type) and issubclass(model, StepKeys)):
        raise PluginError(f"{where}: its 'model' must be a subclass of StepKeys")
    if entry.name in COMMON_KEYS:
        raise PluginError(f"{where}: the name is a key every step has ({', '.join(COMMON_KEYS)})")
    keys = {f.alias or n for n, f in model.model_fields.items()}
    if entry.name not in keys:
        raise PluginError(f"{where}: its model has no key '{entry.name}' for the step's main argument")

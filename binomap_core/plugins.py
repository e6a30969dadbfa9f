"""The plugin manager and the name registries built on it.

Built-in plugins and third-party ones go through the same :class:`pluggy.PluginManager`; a
registry per kind maps unique names to registered objects, detects duplicates and lists the
available names in its errors.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache
from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

import pluggy

from binomap_core import hookspecs
from binomap_core.errors import DuplicatePluginError, PluginError, UnknownPluginError

hookimpl = pluggy.HookimplMarker(hookspecs.PROJECT)
"""Decorate a plugin's hook implementations with this marker."""

ENTRY_POINT_GROUP = hookspecs.PROJECT

ALLOW_ENV = "BINOMAP_PLUGINS"
"""Environment variable: a comma-separated allow-list of entry-point names to load. Unset loads
all; ``none`` loads only the built-ins."""

BUILTIN_PLUGINS: tuple[str, ...] = (
    "binomap_core.runtime.builtin",
    "binomap_core.runtime.instruct.plugin",
    "binomap_core.objects.plugin",
    "binomap_core.perception.plugin",
    "binomap_core.grasping.plugin",
    "binomap_adapters.plugin",
    "binomap_core.demo.plugin",
    "binomap_core.stages.adapt.plugin",
    "binomap_core.runtime.instruct.language_model.plugin",
    "binomap_skills.poking.plugin:PLUGIN",
    "binomap_skills.pivoting.plugin:PLUGIN",
    "binomap_skills.pushing.plugin:PLUGIN",
    "binomap_skills.wrapping.plugin:PLUGIN",
)
"""The built-in plugins, registered through the same manager as third-party ones: a module of hook
functions, or ``module:attribute`` for a plugin object (a skill's
:class:`~binomap_core.skill.package.SkillPackage`)."""

KINDS: dict[str, str] = {
    "skill": "binomap_skills",
    "size_rule": "binomap_size_rules",
    "height_rule": "binomap_height_rules",
    "depth_rule": "binomap_depth_rules",
    "robot": "binomap_robots",
    "object_category": "binomap_object_categories",
    "perception_backend": "binomap_perception_backends",
    "grasp_generator": "binomap_grasp_generators",
    "task_planner": "binomap_task_planners",
    "hand_tracker": "binomap_hand_trackers",
    "contact_verifier": "binomap_contact_verifiers",
    "composer_step": "binomap_composer_steps",
    "composer_predicate": "binomap_composer_predicates",
    "task_pair": "binomap_task_pairs",
    "nominal_motion": "binomap_nominal_motions",
}
"""Plugin kind -> the registration hook that fills it."""

T = TypeVar("T")


@dataclass(frozen=True)
class Registration(Generic[T]):
    """One registered object, with the plugin and distribution it came from."""

    kind: str
    name: str
    obj: T
    plugin: str
    distribution: str


class Registry(Generic[T]):
    """The registered objects of one kind, by unique name."""

    def __init__(self, kind: str, entries: list[Registration[T]]) -> None:
        self.kind = kind
        self._entries: dict[str, Registration[T]] = {}
        for entry in entries:
            previous = self._entries.get(entry.name)
            if previous is not None and not getattr(entry.obj, "override", False):
                if getattr(previous.obj, "override", False):
                    continue
                raise DuplicatePluginError(kind, entry.name, [previous.plugin, entry.plugin])
            self._entries[entry.name] = entry

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._entries)

    def get(self, name: str) -> T:
        """The object registered as ``name``.

        Raises:
            UnknownPluginError: no such name; the message lists the available ones.
        """
        try:
            return self._entries[name].obj
        except KeyError:
            raise UnknownPluginError(self.kind.replace("_", " "), name, self._entries) from None

    def registration(self, name: str) -> Registration[T]:
        """The full registration of ``name`` (see :meth:`get`)."""
        self.get(name)
        return self._entries[name]

    def __iter__(self) -> Iterator[Registration[T]]:
        return iter(self._entries[n] for n in self.names())

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __len__(self) -> int:
        return len(self._entries)


def _allowed_entry_points() -> set[str] | None:
    raw = os.environ.get(ALLOW_ENV)
    if raw is None:
        return None
    names = {n.strip() for n in raw.split(",") if n.strip()}
    return set() if names == {"none"} else names


def build_plugin_manager(
    extra_plugins: tuple[Any, ...] = (), load_entry_points: bool = True
) -> pluggy.PluginManager:
    """A fresh manager with the built-ins, the allowed entry points and ``extra_plugins``.

    Raises:
        PluginError: a plugin's module cannot be imported, or a hookimpl matches no hookspec.
    """
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    for spec in BUILTIN_PLUGINS:
        modname, _, attribute = spec.partition(":")
        module = importlib.import_module(modname)
        pm.register(getattr(module, attribute) if attribute else module, name=spec)
    if load_entry_points:
        allowed = _allowed_entry_points()
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if allowed is not None and ep.name not in allowed:
                continue
            if pm.get_plugin(ep.name) is not None:
                continue
            try:
                plugin = ep.load()
            except Exception as exc:
                raise PluginError(f"plugin '{ep.name}' ({ep.value}) failed to load: {exc}") from exc
            dist = ep.dist.name if ep.dist is not None else "unknown"
            pm.register(plugin, name=ep.name)
            _DISTRIBUTIONS[ep.name] = dist
    for plugin in extra_plugins:
        pm.register(plugin)
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        raise PluginError(f"plugin '{exc.plugin}' is malformed: {exc}") from exc
    return pm


_DISTRIBUTIONS: dict[str, str] = {}


def _distribution(pm: pluggy.PluginManager, plugin: object) -> str:
    name = pm.get_name(plugin) or ""
    if name in BUILTIN_PLUGINS:
        return "binomap"
    return _DISTRIBUTIONS.get(name, "local")


@cache
def plugin_manager() -> pluggy.PluginManager:
    """The process-wide manager (built once)."""
    return build_plugin_manager()


def collect(kind: str, pm: pluggy.PluginManager | None = None) -> Registry[Any]:
    """Build the registry of ``kind`` by calling its registration hook on every plugin.

    Raises:
        UnknownPluginError: ``kind`` is not a plugin kind.
        PluginError: a hook returned something that is not a list of named objects.
    """
    if kind not in KINDS:
        raise UnknownPluginError("plugin kind", kind, KINDS)
    pm = pm or plugin_manager()
    caller = getattr(pm.hook, KINDS[kind])
    entries: list[Registration[Any]] = []
    # Each implementation is called on its own so that every registration keeps its source.
    for impl in reversed(caller.get_hookimpls()):
        result = impl.function()
        if result is None:
            continue
        if not isinstance(result, list | tuple):
            raise PluginError(
                f"{impl.plugin_name}.{KINDS[kind]} must return a list, got {type(result).__name__}"
            )
        for obj in result:
            name = getattr(obj, "name", None)
            if not isinstance(name, str) or not name:
                raise PluginError(f"{impl.plugin_name}.{KINDS[kind]} returned {obj!r} without a 'name'")
            entries.append(Registration(kind, name, obj, impl.plugin_name, _distribution(pm, impl.plugin)))
    return Registry(kind, entries)


@cache
def registry(kind: str) -> Registry[Any]:
    """The cached registry of ``kind`` on the process-wide manager."""
    return collect(kind)


def get(kind: str, name: str) -> Any:
    """Shortcut for ``registry(kind).get(name)``."""
    return registry(kind).get(name)

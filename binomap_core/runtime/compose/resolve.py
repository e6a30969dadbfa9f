"""Resolving a task's steps: for each step mapping, find the one key that names its type, validate
its keys with that type's model, let the type resolve its names, then do the same for the steps
inside it. Includes are read here too, with cycle detection.

Names bound with ``as:`` are visible, as ``{name}``, to the steps after the binding step in the same
list and to everything nested in them; a ``for_each`` binds its ``as:`` for its own steps. An
included task sees none of the including task's names (so that it validates on its own) and binds
none for it.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from binomap_core.errors import ConfigError
from binomap_core.plugins import Registry
from binomap_core.runtime.compose.catalog import Catalog
from binomap_core.runtime.compose.keys import COMMON_KEYS, ConditionKeys, Recovery, StepKeys
from binomap_core.runtime.compose.source import Loc, SourceFile, key_path, read_task_file
from binomap_core.runtime.compose.task import Binding, Condition, Location, ObjectRef, Step
from binomap_core.scenes.model import SceneFile, SceneObject

T = TypeVar("T")

MAX_STEPS = 1000
"""The most steps a task may hold, includes expanded (a bound on what a file can make the loader
do: YAML aliases can repeat a step list exponentially) [-]."""
MAX_DEPTH = 20
"""The deepest steps may nest inside one another, across includes [-]."""
VARIABLE = re.compile(r"\{([^{}]*)\}")
"""A use of a bound name in a string: ``{name}``."""
ROBOT_NAME = "robot"
"""The name a path may use for the task's robot: ``out/primitives/{robot}/pivoting-bowl.json``."""


def is_file(path: Path) -> bool:
    """Whether ``path`` is a regular file; a path the OS cannot even look up is not one."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


@dataclass
class TaskState:
    """What one load of a task shares across its steps and files.

    Fields:
        catalog: the registries the task is checked against.
        scene: the task's scene; scene_path: its file.
        robot: the robot the task runs on.
        require_primitives: a primitive file that does not exist is an error (otherwise it is
            listed in :attr:`missing`).
        steps: how many steps were resolved so far.
        ids: every step id so far, with where its step starts.
        missing: primitive files named that do not exist yet.
        includes: the chain of task files being read, outermost first (resolved paths).
    """

    catalog: Catalog
    scene: SceneFile
    scene_path: Path
    robot: str
    require_primitives: bool
    steps: int = 0
    ids: dict[str, Location] = field(default_factory=dict)
    missing: list[Path] = field(default_factory=list)
    includes: tuple[Path, ...] = ()


@dataclass(frozen=True)
class Scope:
    """The names bound where a step stands."""

    bindings: Mapping[str, Binding] = field(default_factory=dict)

    def with_(self, binds: Iterable[Binding]) -> Scope:
        """This scope with ``binds`` added (a name bound again stands for the new binding)."""
        added = {b.name: b for b in binds}
        return self if not added else Scope({**self.bindings, **added})


class StepContext:
    """What a step type sees while it resolves one step: the task (scene, robot, registries), the
    names bound where the step stands, and helpers that check a key's value and raise one error
    located at that key.

    A ``key`` is the key's name in the step's mapping, or a path below it (``("pre", 0, "object")``).
    """

    def __init__(
        self,
        state: TaskState,
        source: SourceFile,
        loc: Loc,
        scope: Scope,
        step_id: str,
        prefix: str,
        depth: int,
    ) -> None:
        self._state = state
        self._source = source
        self._loc = loc
        self.scope = scope
        self.id = step_id
        self._prefix = prefix
        self._depth = depth

    def seeing(self, binds: Iterable[Binding]) -> StepContext:
        """This context with ``binds`` added to its scope (what a step's post conditions see)."""
        return StepContext(
            self._state,
            self._source,
            self._loc,
            self.scope.with_(binds),
            self.id,
            self._prefix,
            self._depth,
        )

    # ------------------------------------------------------------------ the task
    @property
    def catalog(self) -> Catalog:
        """The registries."""
        return self._state.catalog

    @property
    def scene(self) -> SceneFile:
        """The task's scene."""
        return self._state.scene

    @property
    def robot(self) -> str:
        """The robot the task runs on."""
        return self._state.robot

    @property
    def require_primitives(self) -> bool:
        """Whether a primitive file that does not exist yet is an error."""
        return self._state.require_primitives

    @property
    def location(self) -> Location:
        """Where the step starts."""
        return self._source.location(self._loc)

    def note_missing_primitive(self, path: Path) -> None:
        """Record that the primitive file ``path`` does not exist yet."""
        if path not in self._state.missing:
            self._state.missing.append(path)

    def scene_object(self, name: str) -> SceneObject:
        """The scene's object ``name`` (one of an :class:`ObjectRef`'s candidates)."""
        return next(o for o in self.scene.objects if o.name == name)

    # ------------------------------------------------------------------ errors and lookups
    def error(
        self,
        key: str | Loc,
        message: str,
        *,
        on_key: bool = False,
        choices: Iterable[str] = (),
        value: str | None = None,
    ) -> ConfigError:
        """An error about ``key`` of the step, marked at its value (``on_key``: at the key)."""
        return self._source.error(
            (*self._loc, *_as_loc(key)), message, key=on_key, choices=choices, value=value
        )

    def lookup(self, registry: Registry[T], name: str, key: str | Loc, what: str | None = None) -> T:
        """The object registered as ``name``.

        Raises:
            ConfigError: no such name (the message names the closest registered one).
        """
        if name not in registry:
            noun = what or registry.kind.replace("_", " ")
            raise self.error(key, f"unknown {noun} '{name}'", choices=registry.names(), value=name)
        return registry.get(name)

    # ------------------------------------------------------------------ values
    def object(self, key: str | Loc, text: str) -> ObjectRef:
        """The object named by ``text``: a scene object's name, or a bound ``{name}``.

        Raises:
            ConfigError: an unknown object, an unbound name, a name bound to a list, or a template.
        """
        match = VARIABLE.fullmatch(text)
        if match is not None:
            binding = self.binding(key, match.group(1), many=False)
            return ObjectRef(text, binding.name, binding.candidates)
        if VARIABLE.search(text):
            raise self.error(key, f"an object is a scene object's name or one bound {{name}}, got '{text}'")
        names = [o.name for o in self.scene.objects]
        if text not in names:
            raise self.error(key, f"unknown object '{text}' in the scene", choices=names, value=text)
        return ObjectRef(text, None, (text,))

    def text(self, key: str | Loc, text: str) -> str:
        """``text``, once every ``{name}`` in it is bound to one object (or is ``{robot}``).

        Raises:
            ConfigError: an unbound name, or a name bound to a list.
        """
        for match in VARIABLE.finditer(text):
            if match.group(1) != ROBOT_NAME:
                self.binding(key, match.group(1), many=False)
        return text

    def path(self, key: str | Loc, text: str) -> Path:
        """The file ``text`` names, relative to the task file (normalised: ``a/../b`` is ``b``), with
        ``{robot}`` replaced by the task's robot.

        Raises:
            ConfigError: the path uses another ``{name}``.
        """
        for match in VARIABLE.finditer(text):
            if match.group(1) != ROBOT_NAME:
                raise self.error(key, f"a path may use only {{{ROBOT_NAME}}}, not '{match.group(0)}'")
        return Path(
            os.path.normpath(self._source.path.parent / text.replace(f"{{{ROBOT_NAME}}}", self.robot))
        )

    def binding(self, key: str | Loc, name: str, *, many: bool) -> Binding:
        """The binding of ``name`` where the step stands; ``many``: it must be a list.

        Raises:
            ConfigError: ``name`` is not bound, or is bound to one object where a list is needed
                (or the reverse).
        """
        found = self.scope.bindings.get(name)
        if found is None:
            raise self.error(
                key,
                f"unbound name '{{{name}}}': no step before this one binds it with 'as'",
                choices=self.scope.bindings,
                value=name,
            )
        if found.many and not many:
            raise self.error(key, f"'{{{name}}}' is a list of objects: go over it with for_each")
        if many and not found.many:
            raise self.error(
                key, f"'{name}' is one object, not a list (a perceive step with all: true binds a list)"
            )
        return found

    def new_binding(self, key: str | Loc, name: str, *, many: bool, candidates: Sequence[str]) -> Binding:
        """A binding of ``name`` to ``candidates`` (the scene objects it may stand for).

        Raises:
            ConfigError: ``name`` is reserved (``robot``).
        """
        if name == ROBOT_NAME:
            raise self.error(
                key, f"'{ROBOT_NAME}' is reserved: paths use {{{ROBOT_NAME}}} for the task's robot"
            )
        return Binding(name, many, tuple(candidates))

    def condition(
        self, prefix: Loc, predicate_key: str, predicate: str, obj: str, other: str | None
    ) -> Condition:
        """The condition ``predicate`` of ``obj`` (and ``other``), written at ``prefix`` in the step
        with the predicate under ``predicate_key``.

        Raises:
            ConfigError: an unknown predicate or object, or ``other`` missing for a relation or
                given to a predicate of one object.
        """
        found = self.lookup(self.catalog.predicates, predicate, (*prefix, predicate_key), "predicate")
        subject = self.object((*prefix, "object"), obj)
        related = None
        if found.relation:
            if other is None:
                raise self.error(prefix, f"predicate '{predicate}' relates two objects: it needs 'other'")
            related = self.object((*prefix, "other"), other)
        elif other is not None:
            raise self.error((*prefix, "other"), f"predicate '{predicate}' takes one object, not 'other'")
        return Condition(predicate, subject, related, self._source.location((*self._loc, *prefix)))

    # ------------------------------------------------------------------ nested steps
    def steps(
        self, key: str, items: Sequence[dict[str, Any]], binds: Iterable[Binding] = ()
    ) -> tuple[Step, ...]:
        """The steps ``items`` written under ``key``, resolved where this step stands, with
        ``binds`` added for them."""
        return resolve_steps(
            self._state,
            self._source,
            items,
            (*self._loc, key),
            self.scope.with_(binds),
            self._prefix,
            self._depth + 1,
        )

    def include(self, key: str, path: Path) -> tuple[Step, ...]:
        """The steps of the task file ``path``, included by this step (their ids start with this
        step's id and a dot).

        Raises:
            ConfigError: no such file, an include cycle, an included task with another scene or
                its own robot, or any error of its steps (located in the included file).
        """
        if not is_file(path):
            raise self.error(key, f"no such task file: {path}")
        resolved = path.resolve()
        chain = self._state.includes
        if resolved in chain:
            cycle = [p.name for p in chain[chain.index(resolved) :]] + [resolved.name]
            raise self.error(key, f"include cycle: {' -> '.join(cycle)}")
        source, task_file = read_task_file(path, self._source.location((*self._loc, key)))
        scene = path.parent / task_file.scene
        if not is_file(scene) or scene.resolve() != self._state.scene_path.resolve():
            raise source.error(
                ("scene",),
                f"an included task must name the scene of the task that includes it ({self._state.scene_path})",
            )
        if task_file.robot is not None:
            raise source.error(
                ("robot",), "an included task may not set the robot: the task that is run sets it"
            )
        self._state.includes = (*chain, resolved)
        try:
            return resolve_steps(
                self._state, source, task_file.steps, ("steps",), Scope(), f"{self.id}.", self._depth + 1
            )
        finally:
            self._state.includes = chain


def _as_loc(key: str | Loc) -> Loc:
    return (key,) if isinstance(key, str) else key


def resolve_steps(
    state: TaskState,
    source: SourceFile,
    items: Sequence[dict[str, Any]],
    loc: Loc,
    scope: Scope,
    prefix: str,
    depth: int,
) -> tuple[Step, ...]:
    """Resolve the steps ``items`` written at ``loc`` in ``source``, in order, each seeing the
    names the steps before it bound; ids start with ``prefix``.

    Raises:
        ConfigError: the first error of any step, located in its file.
    """
    out: list[Step] = []
    for i, data in enumerate(items):
        step = _resolve_step(state, source, data, (*loc, i), scope, prefix, depth)
        out.append(step)
        scope = scope.with_(step.binds)
    return tuple(out)


def _resolve_step(
    state: TaskState,
    source: SourceFile,
    data: dict[str, Any],
    loc: Loc,
    scope: Scope,
    prefix: str,
    depth: int,
) -> Step:
    state.steps += 1
    if state.steps > MAX_STEPS:
        raise source.error(loc, f"the task holds more than {MAX_STEPS} steps")
    if depth > MAX_DEPTH:
        raise source.error(loc, f"steps nest deeper than {MAX_DEPTH} levels")
    type_name = _type_key(state.catalog, source, data, loc)
    step_type = state.catalog.steps.get(type_name)
    keys: StepKeys = source.validate(step_type.model, data, loc)
    step_id = prefix + (keys.id or key_path(loc))
    where = source.location(loc)
    if step_id in state.ids:
        raise source.error(
            (*loc, "id"), f"step id '{step_id}' is used twice (first at {state.ids[step_id]})", key=True
        )
    state.ids[step_id] = where
    ctx = StepContext(state, source, loc, scope, step_id, prefix, depth)
    _check_recovery(ctx, keys)
    pre = _conditions(ctx, "pre", keys.pre)
    resolved = step_type.resolve(keys, ctx)
    after = ctx.seeing(resolved.binds)
    return Step(
        id=step_id,
        type=type_name,
        keys=keys,
        args=resolved.args,
        location=where,
        pre=pre,
        post=_conditions(after, "post", keys.post),
        retry=keys.retry,
        recovery=keys.recovery,
        fallback=ctx.steps("fallback", keys.fallback),
        on_failure=ctx.steps("on_failure", keys.on_failure),
        children=resolved.children,
        binds=resolved.binds,
    )


def _type_key(catalog: Catalog, source: SourceFile, data: dict[str, Any], loc: Loc) -> str:
    """The one key of the step mapping ``data`` that names a registered step type."""
    named = [k for k in data if k in catalog.steps]
    if len(named) == 1:
        return str(named[0])
    if named:
        raise source.error(
            (*loc, named[1]),
            f"a step has exactly one key naming its type, this one has {len(named)}: {', '.join(named)}",
            key=True,
        )
    unknown = [str(k) for k in data if k not in COMMON_KEYS]
    if unknown:
        raise source.error(
            (*loc, unknown[0]),
            f"unknown step type '{unknown[0]}'",
            key=True,
            choices=catalog.steps.names(),
            value=unknown[0],
        )
    raise source.error(loc, "a step needs one key naming its type", choices=catalog.steps.names())


def _check_recovery(ctx: StepContext, keys: StepKeys) -> None:
    """A retry count, fallback or on_failure steps that the step's ``recovery`` never reaches is an
    error: the file says two contradicting things."""
    for name, rung, used in (
        ("retry", Recovery.RETRY, keys.retry > 0),
        ("fallback", Recovery.FALLBACK, bool(keys.fallback)),
        ("on_failure", Recovery.ON_FAILURE, bool(keys.on_failure)),
    ):
        if used and not keys.recovery.reaches(rung):
            raise ctx.error(
                name,
                f"'{name}' is never used: 'recovery: {keys.recovery}' stops below '{rung}'",
                on_key=True,
            )


def _conditions(ctx: StepContext, key: str, items: Sequence[ConditionKeys]) -> tuple[Condition, ...]:
    return tuple(
        ctx.condition((key, i), "predicate", c.predicate, c.object, c.other) for i, c in enumerate(items)
    )

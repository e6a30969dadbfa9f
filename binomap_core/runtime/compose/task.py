"""A loaded task: its scene, robot and steps, every name resolved and every step located in its
file. This is what :func:`~binomap_core.runtime.compose.load.load_task` returns."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from binomap_core.runtime.compose.keys import Recovery, StepKeys
from binomap_core.scenes.model import SceneFile

A = TypeVar("A")


@dataclass(frozen=True)
class Location:
    """Where something is written: a file and a 1-based line and column."""

    path: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Binding:
    """A name bound by a step (``as:``), usable as ``{name}`` by the steps after it.

    Fields:
        name: the bound name.
        many: it stands for a list of objects (``for_each`` goes over it), not for one.
        candidates: the scene objects it may stand for, in the scene's order.
    """

    name: str
    many: bool
    candidates: tuple[str, ...]


@dataclass(frozen=True)
class ObjectRef:
    """An object as a step names it.

    Fields:
        text: as written: a scene object's name, or ``{name}`` for a bound one.
        variable: the bound name, or ``None`` for a scene object.
        candidates: the scene objects it may stand for (one for a scene object).
    """

    text: str
    variable: str | None
    candidates: tuple[str, ...]


@dataclass(frozen=True)
class Condition:
    """A predicate of an object (and of another, for a relation), as a ``check`` step or a step's
    ``pre`` or ``post`` names it."""

    predicate: str
    object: ObjectRef
    other: ObjectRef | None
    location: Location


@dataclass(frozen=True)
class Resolved(Generic[A]):
    """What a step type makes of a step's keys.

    Fields:
        args: the type's resolved arguments (``None`` for a pure container such as ``sequence``).
        children: the steps it contains (a sequence's, a for_each's body, an included task's).
        binds: the names it binds for the steps after it.
    """

    args: A
    children: tuple[Step, ...] = ()
    binds: tuple[Binding, ...] = ()


@dataclass(frozen=True)
class Step:
    """One step of a task, resolved.

    Fields:
        id: its unique id: the ``id`` key, or its path in its file (``steps[2].fallback[0]``); an
            included step's id starts with the including step's id and a dot.
        type: the step type's name (``skill``, ``check``, ...).
        keys: the validated YAML keys (the step type's model).
        args: what the step type resolved from them (its own dataclass).
        location: where the step starts in its file.
        pre, post: the conditions before and after it.
        retry: the retry count [-].
        recovery: how far up the recovery ladder it may go.
        fallback, on_failure: its alternative and last-resort steps.
        children: the steps it contains.
        binds: the names it binds for the steps after it.
    """

    id: str
    type: str
    keys: StepKeys
    args: Any
    location: Location
    pre: tuple[Condition, ...]
    post: tuple[Condition, ...]
    retry: int
    recovery: Recovery
    fallback: tuple[Step, ...]
    on_failure: tuple[Step, ...]
    children: tuple[Step, ...]
    binds: tuple[Binding, ...]

    def walk(self) -> Iterator[Step]:
        """This step, then every step inside it (children, fallback, on_failure), depth first."""
        yield self
        for inner in (*self.children, *self.fallback, *self.on_failure):
            yield from inner.walk()


@dataclass(frozen=True)
class Task:
    """A validated task.

    Fields:
        name: the task's name.
        path: its file.
        scene_path: its scene file.
        scene: the scene.
        robot: the robot it runs on: the ``robot`` given to the loader, else the task's, else the
            scene's.
        steps: its top-level steps, includes expanded.
        missing_primitives: primitive files the steps name that do not exist yet (only when loaded
            with ``require_primitives=False``), in the order first named.
    """

    name: str
    path: Path
    scene_path: Path
    scene: SceneFile
    robot: str
    steps: tuple[Step, ...]
    missing_primitives: tuple[Path, ...] = ()

    def walk(self) -> Iterator[Step]:
        """Every step, depth first, in file order."""
        for step in self.steps:
            yield from step.walk()
